"""Lost-line recovery: a bounded search for the line before the alert (an AuRA behaviour beside the thesis').

The thesis' robot stops and alerts when its sensors have seen bare floor for ``lost_after_s``
(the "lost" state, Table 4.6). With recovery on (missions, ``ControllerConfig.recovery``), that moment
starts a search first, measured on the encoders alone:

1. sweep: turn on the spot to ``search_angle_rad`` left, then to the same angle right, then back
   to the heading it had (the line is often just beside the sensors);
2. back: drive straight backwards by the distance driven since the line was last seen, plus a
   margin, along the heading it came (the way it left the line).

As soon as either sensor sees the line again the robot turns on the spot towards it until the
sensors are centred on it (at most ``ALIGN_MAX_RAD``), and the plan resumes from where the odometry
stood when the search began (less what the robot backed); the line behaviour takes it from there.
Only when the search is over without the line does the robot alert (lost). A run searches at
most ``MAX_SEARCHES`` times.
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

from .odometry import is_rotation
from .perception import FREE, LOST, OBSTRUCTED

__all__ = [
    "SearchParams",
    "params",
    "search",
    "recover",
    "IDLE",
    "LEFT",
    "FAILED",
    "ALIGN_LEFT",
    "ALIGN_RIGHT",
    "MAX_SEARCHES",
    "ALIGN_MAX_RAD",
]

#: search phases: idle, sweep left, sweep right, back to the heading, drive back, failed, turning onto
#: the line found to its left, to its right
IDLE, LEFT, RIGHT, CENTRE, BACK, FAILED, ALIGN_LEFT, ALIGN_RIGHT = 0, 1, 2, 3, 4, 5, 6, 7
#: the most a robot turns [rad] to centre on the line it found
ALIGN_MAX_RAD = 1.6
#: searches a run may make before a lost line is final
MAX_SEARCHES = 3

SearchParams = namedtuple("SearchParams", ["angle_rad", "speed_m_s", "back_margin_m"])


@njit(cache=True)
def params(p):
    """The search's fields of the shared record ``p`` (``layout.SHARED``)."""
    return SearchParams(p["search_angle_rad"], p["search_speed_m_s"], p["search_back_margin_m"])


@njit(cache=True, forceinline=True, _nrt=False)
def search(sr, rn, srch, wheels, line_seen, ds):
    """One step of the search ``srch`` (:func:`recover`'s tuple: its phase, the ticks at its start, the
    metres to back at most, the angle [rad] turned when the line was found). The turned angle and
    the backed distance come from the encoder ticks of ``wheels`` (a ``state.Wheels``; ``rn.tick_m``
    [m] a tick, wheel base ``rn.l`` [m]); ``ds`` [m] is the line's offset (left positive). Returns
    (phase, left and right wheel commands [m/s], metres backed, angle turned [rad]): ``IDLE`` when
    the robot is back on the line, ``FAILED`` when the search is over without it."""
    phase, tl0, tr0, _, back_m, _, _, turned_found = srch
    d_l = (wheels.tick_left - tl0) * rn.tick_m
    d_r = (wheels.tick_right - tr0) * rn.tick_m
    turned = (d_r - d_l) / rn.l
    backed = max(-0.5 * (d_l + d_r), 0.0)
    v = sr.speed_m_s
    if phase == ALIGN_LEFT or phase == ALIGN_RIGHT:
        side = ds if phase == ALIGN_LEFT else -ds
        if (line_seen and side <= 0.0) or abs(turned - turned_found) > ALIGN_MAX_RAD:
            return IDLE, 0.0, 0.0, backed, turned
    elif line_seen:
        phase = ALIGN_LEFT if ds > 0.0 else ALIGN_RIGHT
        if ds == 0.0:
            return IDLE, 0.0, 0.0, backed, turned
    if phase == LEFT and turned >= sr.angle_rad:
        phase = RIGHT
    if phase == RIGHT and turned <= -sr.angle_rad:
        phase = CENTRE
    if phase == CENTRE and turned >= 0.0:
        phase = BACK
    if phase == BACK and backed >= back_m:
        phase = FAILED
    if phase == LEFT or phase == CENTRE or phase == ALIGN_LEFT:
        return phase, -v, v, backed, turned
    if phase == RIGHT or phase == ALIGN_RIGHT:
        return phase, v, -v, backed, turned
    if phase == BACK:
        return phase, -v, -v, backed, turned
    return phase, 0.0, 0.0, backed, turned


@njit(cache=True, forceinline=True, _nrt=False)
def recover(sr, rn, plan, ctl, wheels, odo, senses, done):
    """The lost-line search (:func:`search`) in place of the lost alert: started when the perception
    (``senses.state``) says lost (not during a rotation in place, nor when the plan is ``done``),
    driven until the robot is back on the line (the plan resumes at the odometry [m] ``odo`` the
    search began with, less twice the distance backed) or the search fails (lost). ``ctl.search`` =
    (phase, ticks at its start left and right, odometry then [m], distance to back [m], searches
    made, odometry when the line was last seen [m], angle turned when the line was found [rad]);
    ``wheels`` (a ``state.Wheels``) holds the ticks and this step's commands. Returns (state, wheel
    commands [m/s], odometry [m], the search's tuple)."""
    phase, tl0, tr0, odo_start, back_m, n_search, odo_seen, turned_found = ctl.search
    _, _, seg_vl, seg_vr, _ = plan
    state, vc_l, vc_r, line_seen = senses.state, wheels.cmd_left_m_s, wheels.cmd_right_m_s, not senses.floor
    if phase == IDLE:
        if line_seen:
            odo_seen = odo
        if state != LOST or n_search >= MAX_SEARCHES or done or is_rotation(ctl.segment, seg_vl, seg_vr):
            return state, vc_l, vc_r, odo, (phase, tl0, tr0, odo_start, back_m, n_search, odo_seen, turned_found)
        phase, tl0, tr0, odo_start, n_search = LEFT, wheels.tick_left, wheels.tick_right, odo, n_search + 1
        # back to where the sensors last saw the line: the distance driven since, and their lead
        back_m = 0.5 * max(odo - odo_seen, 0.0) + sr.back_margin_m
    elif state == OBSTRUCTED:
        return state, vc_l, vc_r, odo, (IDLE, tl0, tr0, odo_start, back_m, n_search, odo_seen, 0.0)
    was = phase
    phase, v_l, v_r, backed, turned = search(
        sr, rn, (phase, tl0, tr0, odo_start, back_m, n_search, odo_seen, turned_found), wheels, line_seen, ctl.delta_s_m
    )
    if (phase == ALIGN_LEFT or phase == ALIGN_RIGHT) and was != phase:
        turned_found = turned
    if phase == IDLE:
        odo = odo_start - 2.0 * backed
        odo_seen = odo
        state = FREE
    elif phase != FAILED:
        state = FREE
        vc_l, vc_r = v_l, v_r
    return state, vc_l, vc_r, odo, (phase, tl0, tr0, odo_start, back_m, n_search, odo_seen, turned_found)
