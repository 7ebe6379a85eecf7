"""``topotrack bench``: every performance figure beside the baseline it is measured against, in the
same run (``main``: the run and its table; ``reference``: the plain-Python closed loop;
``minimal_kernel``: the minimal compiled closed loop; ``kernel_phases``: a step timed by phase;
``maps``, ``map_files``: map loading and path queries against rustworkx, networkx, scipy;
``missions``: multi-stop orders against OR-Tools, tours against networkx; ``sweep``: campaigns;
``firmware``: the chip in the loop)."""
