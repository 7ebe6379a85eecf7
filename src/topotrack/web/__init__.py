"""A local web app: draw a map, plan by clicking, drive the robot and watch it (``topotrack view``)."""
