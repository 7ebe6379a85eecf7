"""Execution: the controller's settings (``controller``: :class:`~.controller.ControllerConfig`), its weight
tables (``weights``: Table 4.6), the line calibration fit (``calibration``: Table 4.1) and the AuRA
escalation policy (``escalation``: annex A.4). The compiled schemas and perception themselves live in
``simulation/kernel`` (``schemas.py``, ``perception.py``)."""
