"""Index layout of the arrays passed to the compiled kernel (shared by the kernel and the engine).

The kernel takes plain float64 arrays so that numba compiles it once; these names say which
slot holds what. Units are SI.
"""

# --- shared scalar parameters: sp[...] ---------------------------------------------------
DT = 0
WHEEL_BASE = 1
WHEEL_RADIUS = 2
V_MAX = 3
DEAD_BAND = 4
LINE_HALF_WIDTH = 5
GAIN_WIDTH = 6          # w in eq. 3.15-3.16
MODE = 7                # 0 kinematic, 1 dynamic
SCHEDULE = 8            # 0 by time, 1 by odometry
OFFSET_SOURCE = 9       # 0 line sensors, 1 true offset at the axle (CDRT), 2 true offset at the sensors
SENS_FORWARD = 10
SENS_HALF = 11
SENS_SIGMA = 12
FLOOR_L = 13
FLOOR_R = 14
CONTRAST_L = 15
CONTRAST_R = 16
MARK_RATIO = 17
MARK_HALF_WIDTH = 18
MARK_HALF_LENGTH = 19
READ_NOISE = 20
TICK_LENGTH = 21        # wheel travel per encoder tick [m]
SUPPLY_V = 22
WHEEL_PER_MOTOR = 24    # wheel ground speed per motor speed [m/s per rad/s] = r / G
COULOMB = 25
KT = 26
AD00 = 27
AD01 = 28
AD10 = 29
AD11 = 30
BD00 = 31               # input matrix: u = (voltage, load torque)
BD01 = 32
BD10 = 33
BD11 = 34
PID_PERIOD_STEPS = 35
PID_WINDOW = 36         # controller periods in the speed window
KP = 37
KI = 38
KD = 39
FF_GAIN = 40            # duty per m/s of feed-forward (0: none)
DUTY_MAX = 41
N_STEPS = 42
RECORD_EVERY = 43
OBSTACLE_RADIUS = 44
FRONT = 45              # bumper ahead of the axle [m]
LOCATE_WINDOW = 46      # path points searched either side of the last match
POLY_DEGREE = 48        # ΔM → ΔS calibration polynomial degree; coefficients in `poly`
FLOOR_SEEN = 49         # both readings within this fraction of the contrast of the floor: line lost
POLY_DM_MIN = 50        # ΔM is clamped to the calibration's range before the polynomial
POLY_DM_MAX = 51
STALL_STEPS = 52        # commanded but not moving this many steps: stalled (0: never)
REANCHOR = 53           # 1: re-anchor odometry and the estimated pose at node marks
COV_P0 = 54             # the coverage tables' first lateral position [m] (see kernel.coverage_table)
COV_INV_STEP = 55       # and their points per metre
N_SP = 56

# --- per-robot parameters: rp[i, ...] ----------------------------------------------------
X0 = 0
Y0 = 1
TH0 = 2
KR = 3
W_FREE_GOAL = 4
W_FREE_LINE = 5
W_OBST_GOAL = 6
W_OBST_LINE = 7
W_LOST_GOAL = 8
W_LOST_LINE = 9
NOISE_AMP = 10
HOLD_STEPS = 11
BIAS_L = 12
BIAS_R = 13
SLIP_L = 14
SLIP_R = 15
STUCK_SIDE = 16         # 0 none, 1 left, 2 right
STUCK_STEP = 17
LOST_STEPS = 18         # steps without the line before the robot is lost (0: never)
STOP_ON_ALERT = 19      # 1: obstructed/lost end the run
N_RP = 20

# --- per-robot results: out[i, ...] ------------------------------------------------------
MAX_ERR = 0
SUM_SQ_ERR = 1
N_ERR = 2
T_END = 3
DISTANCE = 4
OUTCOME = 5             # 0 done, 1 obstructed, 2 lost, 3 time out, 4 stalled
FINAL_S = 6
GOAL_DIST = 7
X_END = 8
Y_END = 9
TH_END = 10
XE_END = 11
YE_END = 12
TH_E_END = 13
STOP_S = 14             # progress where the run stopped [m]
LEFT_S = 15             # progress where |lateral error| first exceeded half the line width [m] (-1: never)
LEFT_T = 16             # time of that [s] (-1: never)
N_OUT = 17

OUTCOMES = ("done", "obstructed", "lost", "timeout", "stalled")

# --- recorded time series: rec[i, k, ...] -------------------------------------------------
R_T = 0
R_X = 1
R_Y = 2
R_TH = 3
R_XE = 4
R_YE = 5
R_THE = 6
R_VCL = 7
R_VCR = 8
R_VL = 9
R_VR = 10
R_ERR = 11              # true lateral offset at the axle (left positive)
R_S = 12
R_ERR_SENSOR = 13
R_READ_L = 14
R_READ_R = 15
R_DS = 16               # offset the line behaviour used (ΔS, line left of the robot positive)
R_STATE = 17            # 0 free, 1 obstructed, 2 lost, 3 stalled
R_BUMP = 18             # closed bump switches as a bit mask (bit 0 = leftmost of six)
R_MARK = 19
R_DUTY_L = 20
R_DUTY_R = 21
N_REC = 22
REC_NAMES = ("t_s", "x_m", "y_m", "theta_rad", "x_est_m", "y_est_m", "theta_est_rad", "v_cmd_left_m_s",
             "v_cmd_right_m_s", "v_left_m_s", "v_right_m_s", "lateral_error_m", "progress_m",
             "sensor_lateral_error_m", "reading_left", "reading_right", "delta_s_m", "state", "bump_switches",
             "on_mark", "duty_left", "duty_right")
#: recorded "bump" values are bit masks of the six front switches, bit 0 the leftmost
