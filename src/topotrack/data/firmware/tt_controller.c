/* topotrack's schema controller: see tt_controller.h. Each function names the simulator
 * function it mirrors (src/topotrack/simulation/kernel/...), so that the two stay one design. */
#include <stdlib.h>
#include <string.h>

#include "tt_controller.h"
#include "tt_plan.h"

#define TT_Q 4096L                 /* Q12: odometry units per encoder tick */
#define TT_LINE_END_STEPS 10       /* perception.LINE_END_STEPS */
#define TT_MARK_CANDIDATES 3       /* perception._MARK_CANDIDATES */
#define TT_MAX_SEARCHES 3          /* recovery.MAX_SEARCHES */
enum { IDLE, LEFT, RIGHT, CENTRE, BACK, FAILED, ALIGN_LEFT, ALIGN_RIGHT };  /* recovery phases */

uint16_t tt_state_size(void) { return (uint16_t)sizeof(tt_ctl); }

void tt_init(tt_ctl *c)
{
    memset(c, 0, sizeof *c);
    c->last_seg = -1;
    c->rot_k = -1;
    c->ref_k = -1;
    c->ref_end = 0;
    c->next_node = 1;
}

/* segment k's planned wheel speeds in table units: two signed 12-bit numbers in three bytes */
static int16_t speed_lsb(int16_t k, uint8_t right)
{
    const uint8_t *p = &tt_seg_v[3 * k];
    uint16_t v = right ? (uint16_t)((TT_RD_U8(p + 1) >> 4) | (TT_RD_U8(p + 2) << 4))
                       : (uint16_t)(TT_RD_U8(p) | ((TT_RD_U8(p + 1) & 0x0F) << 8));
    return (int16_t)(v & 0x800 ? v | 0xF000 : v);
}

/* x * c / 2^32 to within one unit: a real coefficient c / 2^32 (< 1) times x. Three 16 x 16-bit
 * products (the chip multiplies 8 x 8 bits; the fourth, low product moves the result by less than a
 * unit), two when |x| < 2^16. */
static int32_t mulhi(int32_t x, uint32_t c)
{
    uint32_t ux = x < 0 ? -(uint32_t)x : (uint32_t)x, hi, m2;
    uint16_t xh = (uint16_t)(ux >> 16), xl = (uint16_t)ux, ch = (uint16_t)(c >> 16), cl = (uint16_t)c;
    m2 = (uint32_t)xl * ch;
    if (xh == 0) {
        hi = (m2 + ((((uint32_t)xl * cl) >> 16) + 0x8000u)) >> 16;
    } else {
        uint32_t m1 = (uint32_t)xh * cl;
        hi = (uint32_t)xh * ch + (m1 >> 16) + (m2 >> 16) + (((m1 & 0xFFFFu) + (m2 & 0xFFFFu) + 0x8000u) >> 16);
    }
    return x < 0 ? -(int32_t)hi : (int32_t)hi;
}

/* odometry.is_rotation: wheels opposite and equal (exact on the integer table) */
static uint8_t is_rotation(int16_t k)
{
    int16_t l = speed_lsb(k, 0);
    return l != 0 && l == -speed_lsb(k, 1);
}

static uint8_t closable(int16_t k) { return (TT_RD_U8(&tt_seg_closable[k >> 3]) >> (k & 7)) & 1; }

/* The planned wheel travel at the end of segment k (k = -1: 0), Q12: the table holds each segment's
 * travel in Q4 ticks; its ends lie half a Q4 step past the Q4 grid (tt_plan.h), where no whole
 * number of ticks can equal them. The sum is kept at the last segment asked for. */
static int32_t end_at(tt_ctl *c, int16_t k)
{
    while (c->ref_k < k) {
        c->ref_k++;
        c->ref_end += (int32_t)TT_RD_U16(&tt_seg_dq4[c->ref_k]) << 8;
    }
    while (c->ref_k > k) {
        c->ref_end -= (int32_t)TT_RD_U16(&tt_seg_dq4[c->ref_k]) << 8;
        c->ref_k--;
    }
    return k < 0 ? 0 : c->ref_end + 128;
}

/* odometry.reanchor_odometry */
static int32_t reanchor(tt_ctl *c, int32_t odo, int32_t target, int32_t max_move)
{
    int16_t k, k0 = c->seg < TT_N_SEG - 1 ? c->seg : TT_N_SEG - 1;
    int32_t lo = odo < target ? odo : target, hi = odo < target ? target : odo;
    if (labs(target - odo) > max_move || TT_N_SEG == 0)
        return odo;
    for (k = k0; k >= 0; k--) {
        if (end_at(c, k) <= lo)
            break;
        if (end_at(c, k - 1) < hi && is_rotation(k))
            return odo;
    }
    for (k = k0 + 1; k < TT_N_SEG && end_at(c, k - 1) < hi; k++)
        if (is_rotation(k))
            return odo;
    return target;
}

/* perception._mark_window, Q12 */
static int32_t mark_window(const tt_ctl *c)
{
    int32_t since = c->odo - c->odo_anchor;
    return TT_MARK_WINDOW_Q + (since > 0 ? since / TT_MARK_WINDOW_DIV : 0);
}

/* perception.localise_at_mark (by the planned odometry; nodes the plan does not pass over are not
 * matched: the firmware keeps no dead-reckoned position) */
static void localise_at_mark(tt_ctl *c)
{
    int32_t window = mark_window(c), best_d = window;  /* d / window < 1, the nearest */
    int8_t best = -1;
    uint8_t j, end = c->next_node + TT_MARK_CANDIDATES;
    if (end > TT_N_NODES)
        end = TT_N_NODES;
    for (j = c->next_node; j < end; j++) {
        int32_t target = TT_RD_I32(&tt_node_target[j]), d;
        if (target == TT_NO_TARGET)
            continue;
        d = labs(target - c->odo);
        if (d < best_d) {
            best_d = d;
            best = (int8_t)j;
        }
    }
    if (best < 0)
        return;
    c->odo = reanchor(c, c->odo, TT_RD_I32(&tt_node_target[best]), window);
    c->odo_anchor = c->odo;
    c->next_node = (uint8_t)(best + 1);
}

/* perception.localise_at_line_end */
static void localise_at_line_end(tt_ctl *c)
{
    int32_t window = mark_window(c), target = TT_LINE_END_TARGET;
    if (!TT_HAS_LINE_END_TARGET || target <= c->odo || target - c->odo > window)
        return;
    c->odo = reanchor(c, c->odo, target, window);
}

/* schemas.close_rotation: returns the segment; may end the rotation and set the odometry. Angles
 * in Q12 ticks of wheel-travel difference: the planned one is the rotation's wheel travel. */
static int16_t close_rotation(tt_ctl *c, int16_t seg_new, uint8_t line_seen, int32_t ds)
{
    int32_t gamma, phi, turn_side, off;
    int16_t after = seg_new > c->rot_k + 1 ? seg_new : c->rot_k + 1;
    if (seg_new < TT_N_SEG && seg_new != c->rot_k && is_rotation(seg_new)) {
        c->rot_k = seg_new;
        c->rot_state = closable(seg_new) ? 1 : 0;
        c->rot_tl0 = c->tick_l;
        c->rot_tr0 = c->tick_r;
        return seg_new;
    }
    if (c->rot_state == 0 || seg_new < c->rot_k)
        return seg_new;
    gamma = end_at(c, c->rot_k) - end_at(c, c->rot_k - 1);
    if (speed_lsb(c->rot_k, 1) < 0)
        gamma = -gamma;
    phi = ((c->tick_r - c->rot_tr0) - (c->tick_l - c->rot_tl0)) << 12;  /* TT_Q */
    turn_side = gamma > 0 ? ds : -ds;
    if (turn_side > TT_ROTATION_ARM_D && line_seen) {
        c->rot_state = 2;
    } else if (c->rot_state == 2 && turn_side <= 0 && line_seen) {
        if (labs(phi - gamma) <= TT_ROTATION_WINDOW_Q) {
            c->odo = end_at(c, c->rot_k);
            c->rot_state = 0;
            return after;
        }
        c->rot_state = 1;
    }
    off = gamma > 0 ? phi - gamma : gamma - phi;
    if (off > TT_ROTATION_WINDOW_Q) {
        c->odo = end_at(c, c->rot_k);
        c->rot_state = 0;
        return after;
    }
    return c->rot_k;
}

/* schemas.next_segment: the segment the odometry says, rotations closed on the line */
static void next_segment(tt_ctl *c, uint8_t line_seen, int32_t ds)
{
    int16_t seg = c->seg;
    while (seg < TT_N_SEG && c->odo >= end_at(c, seg))
        seg++;
    if (TT_CLOSE_ROTATIONS && (c->rot_state > 0 || seg != c->last_seg))
        seg = close_rotation(c, seg, line_seen, ds);
    c->seg = seg;
    c->last_seg = seg;
}

/* one wheel of schemas.command: eq. 3.15 (sign +1, right) or 3.16 (-1, left) and the weighted sum
 * 3.17-3.19 of the planned speed g_lsb [table units] and follow-line's, for dS ds [2^-20 m], taken
 * as (P_goal + P_line) g + P_line (line - g), so that on the line (dS = 0) it is exactly the
 * planned speed times the weights' sum (the dead band's edge is compared exactly); sum is Q30,
 * pl Q31 (mulhi(4 v, sum) = sum v, mulhi(2 v, pl) = pl v) */
static int32_t wheel_command(int16_t g_lsb, int32_t ds, int8_t sign, uint32_t sum, uint32_t pl, uint8_t keep)
{
    int32_t g = (int32_t)g_lsb * (int16_t)TT_SPEED_PER_LSB;  /* a 16 x 16-bit product */
    int32_t t = ds == 0 ? 0 : mulhi((int32_t)(int16_t)ds * g_lsb, TT_K_LINE) << TT_K_LINE_SHIFT;  /* K_R dS V_M 2/w */
    int32_t line = sign > 0 ? g + t : g - t, v;
    line = line < -TT_VMAX_S ? -TT_VMAX_S : (line > TT_VMAX_S ? TT_VMAX_S : line);
    v = sum == (1UL << 30) ? g : mulhi(4 * g, sum);  /* weights summing to 1 (Table 4.6): exact, and fast */
    if (line != g)
        v += mulhi(2 * (line - g), pl);
    if (keep && sum != 0 && labs(g) >= TT_DEAD_BAND_S && labs(v) < TT_DEAD_BAND_S)
        v = g < 0 ? -TT_DEAD_BAND_S : TT_DEAD_BAND_S;  /* schemas.keep_turning */
    return v;
}

/* schemas.command: (0, 0) when the plan is done; a rotation in place follows the plan */
static void command(tt_ctl *c, int32_t ds, uint32_t sum, uint32_t pl)
{
    int16_t g_l, g_r;
    uint8_t along;
    if (c->seg >= TT_N_SEG) {
        c->vc_l = c->vc_r = 0;
        return;
    }
    g_l = speed_lsb(c->seg, 0);
    g_r = speed_lsb(c->seg, 1);
    along = !((g_l < 0) != (g_r < 0) && g_l != 0 && g_r != 0);
    if (!along)
        ds = 0;  /* a rotation in place: eq. 3.15-3.16 assume driving along the line; follow the plan */
    c->vc_l = wheel_command(g_l, ds, -1, sum, pl, along);
    c->vc_r = wheel_command(g_r, ds, 1, sum, pl, along);
}

/* schemas.approach: slowed, both wheels in proportion, to the approach speed once the goal's mark
 * is matched */
static void approach(tt_ctl *c)
{
    uint32_t top = (uint32_t)(labs(c->vc_l) > labs(c->vc_r) ? labs(c->vc_l) : labs(c->vc_r));
    uint32_t num = TT_APPROACH_S, ratio = 0;
    uint8_t i;
    if (TT_APPROACH_S <= 0 || c->next_node < TT_N_NODES || top <= (uint32_t)TT_APPROACH_S)
        return;
    for (i = 0; i < 32; i++) {  /* cap / top in Q32 by long division (cap < top < 2^24) */
        ratio <<= 1;
        num <<= 1;
        if (num >= top) {
            num -= top;
            ratio |= 1;
        }
    }
    c->vc_l = mulhi(c->vc_l, ratio);
    c->vc_r = mulhi(c->vc_r, ratio);
}

/* recovery.search: one step of the search; returns the phase and sets the commands */
static uint8_t search(tt_ctl *c, uint8_t phase, uint8_t line_seen, int32_t ds, int32_t *v_l, int32_t *v_r,
                      int32_t *backed, int32_t *turned)
{
    int32_t d_l = c->tick_l - c->s_tl0, d_r = c->tick_r - c->s_tr0;
    const int32_t v = TT_SEARCH_SPEED_S;
    *turned = d_r - d_l;
    *backed = -(d_l + d_r) * (TT_Q / 2);
    if (*backed < 0)
        *backed = 0;
    *v_l = *v_r = 0;
    if (phase == ALIGN_LEFT || phase == ALIGN_RIGHT) {
        int32_t side = phase == ALIGN_LEFT ? ds : -ds;
        if ((line_seen && side <= 0) || labs(*turned - c->turned_found) > TT_ALIGN_MAX_T)
            return IDLE;
    } else if (line_seen) {
        phase = ds > 0 ? ALIGN_LEFT : ALIGN_RIGHT;
        if (ds == 0)
            return IDLE;
    }
    if (phase == LEFT && *turned >= TT_SEARCH_ANGLE_T)
        phase = RIGHT;
    if (phase == RIGHT && -*turned >= TT_SEARCH_ANGLE_T)
        phase = CENTRE;
    if (phase == CENTRE && *turned >= 0)
        phase = BACK;
    if (phase == BACK && *backed >= c->back_q)
        phase = FAILED;
    if (phase == LEFT || phase == CENTRE || phase == ALIGN_LEFT) {
        *v_l = -v;
        *v_r = v;
    } else if (phase == RIGHT || phase == ALIGN_RIGHT) {
        *v_l = v;
        *v_r = -v;
    } else if (phase == BACK) {
        *v_l = *v_r = -v;
    }
    return phase;
}

/* recovery.recover: the lost-line search in place of the lost alert */
static void recover(tt_ctl *c, uint8_t done, uint8_t line_seen, int32_t ds)
{
    uint8_t was;
    int32_t v_l, v_r;
    int32_t backed, turned;
    if (c->phase == IDLE) {
        int32_t since;
        if (line_seen)
            c->odo_seen = c->odo;
        if (c->state != TT_LOST || c->n_search >= TT_MAX_SEARCHES || done || is_rotation(c->seg))
            return;
        c->phase = LEFT;
        c->s_tl0 = c->tick_l;
        c->s_tr0 = c->tick_r;
        c->odo_start = c->odo;
        c->n_search++;
        since = c->odo - c->odo_seen;
        c->back_q = (since > 0 ? since / 2 : 0) + TT_SEARCH_BACK_Q;
    } else if (c->state == TT_OBSTRUCTED) {
        c->phase = IDLE;
        c->turned_found = 0;
        return;
    }
    was = c->phase;
    c->phase = search(c, c->phase, line_seen, ds, &v_l, &v_r, &backed, &turned);
    if ((c->phase == ALIGN_LEFT || c->phase == ALIGN_RIGHT) && was != c->phase)
        c->turned_found = turned;
    if (c->phase == IDLE) {
        c->odo = c->odo_start - 2 * backed;
        c->odo_seen = c->odo;
        c->state = TT_FREE;
    } else if (c->phase != FAILED) {
        c->state = TT_FREE;
        c->vc_l = v_l;
        c->vc_r = v_r;
    }
}

/* Python's round() of a Q8 number: to the nearest, ties to even */
static int16_t round_q8(int32_t d)
{
    int32_t q = d >> 8, r = d & 0xFF;
    return (int16_t)(r > 128 || (r == 128 && (q & 1)) ? q + 1 : q);
}

/* speed_control.pi_duty: one wheel's duty for reference ref [1e-7 m/s] and `ticks` counted over the
 * window. duty = ff ref + kp e + ki (integ + e dt), e = ref - meas, is taken as
 * (ff + kp + ki dt) ref - (kp + ki dt) meas + ki integ, in Q8 duty: one product with a real
 * coefficient for ref, one by a whole number for the ticks, and ki integ kept from the last
 * period (*ki_integ; refresh_integrals() brings it up to date in the next step, outside the
 * speed loops' step). The integrator counts in (1e-7 m/s) control periods. */
static int16_t pi_duty(int32_t ref, int16_t ticks, int32_t *integ, int32_t *ki_integ, int32_t *prev_err)
{
    int32_t err, duty;
    if (labs(ref) < TT_DEAD_BAND_S) {
        *integ = *prev_err = *ki_integ = 0;
        return 0;
    }
    err = ref - (ticks * TT_MEAS_INT + (((int32_t)ticks * TT_MEAS_FRAC16) >> 16));  /* window_speeds */
    duty = mulhi(ref, TT_C_REF) - ((int32_t)ticks * TT_C_TICK_INT + (((int32_t)ticks * TT_C_TICK_FRAC16) >> 16)) +
           *ki_integ;
    if (TT_C_KD != 0)
        duty += mulhi(err - *prev_err, TT_C_KD);
    *prev_err = err;
    if (labs(duty) > (int32_t)TT_DUTY_MAX * 256)
        return duty < 0 ? -TT_DUTY_MAX : TT_DUTY_MAX;  /* saturated: the integrator holds */
    *integ += err;
    return round_q8(duty);
}

/* ki integ for the next period, computed in the step after the speed loops' */
static void refresh_integrals(tt_ctl *c)
{
    c->ki_integ_l = mulhi(c->integ_l, TT_C_KI);
    c->ki_integ_r = mulhi(c->integ_r, TT_C_KI);
}

/* the two PI loops, every control period */
static void speed_loops(tt_ctl *c)
{
    uint8_t old;
    if (c->pid_left == 0) {
        c->pid_left = TT_PERIOD_STEPS;
        c->hist_pos = c->hist_pos == TT_WINDOW_PERIODS ? 0 : c->hist_pos + 1;
        c->hist[0][c->hist_pos] = c->tick_l;
        c->hist[1][c->hist_pos] = c->tick_r;
        old = c->hist_pos == TT_WINDOW_PERIODS ? 0 : c->hist_pos + 1;
        c->duty_l = pi_duty(c->vc_l, (int16_t)(c->tick_l - c->hist[0][old]), &c->integ_l, &c->ki_integ_l, &c->err_l);
        c->duty_r = pi_duty(c->vc_r, (int16_t)(c->tick_r - c->hist[1][old]), &c->integ_r, &c->ki_integ_r, &c->err_r);
    } else if (c->pid_left == TT_PERIOD_STEPS - 1) {
        refresh_integrals(c);
    }
    c->pid_left--;
}

/* odometry.count_ticks and wheels_still: the ticks counted while the last command was driven */
static void count_ticks(tt_ctl *c, const tt_input *in)
{
    int32_t dl = in->tick_left - c->tick_l, dr = in->tick_right - c->tick_r;
    if (c->started) {
        c->odo += (labs(dl) + labs(dr)) << 12;  /* TT_Q */
        c->still_l = (c->vc_l != 0 && dl == 0) ? c->still_l + 1 : 0;
        c->still_r = (c->vc_r != 0 && dr == 0) ? c->still_r + 1 : 0;
    }
    c->started = 1;
    c->tick_l = in->tick_left;
    c->tick_r = in->tick_right;
}

void tt_step(tt_ctl *c, const tt_input *in)
{
    uint8_t floor, seen_mark, line_seen, done, new_mark, line_end;
    uint32_t pg, pl;
    if (c->outcome == TT_ALERT)
        return;  /* stopped on an alert: the motors stay off */
    count_ticks(c, in);
    /* perception (perception.robot_state, mark_seen, line_offset; line_sensors.floor_seen) */
    floor = in->read_left >= TT_FLOOR_LEFT && in->read_right >= TT_FLOOR_RIGHT;
    c->n_lost = floor ? (c->n_lost < 32767 ? c->n_lost + 1 : c->n_lost) : 0;
    c->state = in->switches ? TT_OBSTRUCTED : (TT_LOST_STEPS > 0 && c->n_lost >= TT_LOST_STEPS) ? TT_LOST : TT_FREE;
    seen_mark = in->read_left >= TT_MARK_LEFT_LO && in->read_left <= TT_MARK_LEFT_HI &&
                in->read_right >= TT_MARK_RIGHT_LO && in->read_right <= TT_MARK_RIGHT_HI;
    line_seen = !(floor || seen_mark);
    if (line_seen) {
        int16_t dm = (int16_t)in->read_left - (int16_t)in->read_right;
        dm = dm < TT_DM_LO ? TT_DM_LO : (dm > TT_DM_HI ? TT_DM_HI : dm);
        c->ds = TT_RD_I16(&tt_delta_s[dm - TT_DM_LO]);
    } else {
        c->ds = 0;
    }
    /* the schema controller */
    next_segment(c, line_seen, c->ds);
    done = c->seg >= TT_N_SEG;
    new_mark = seen_mark && !c->was_mark;
    line_end = TT_LINE_ENDS && c->n_lost == TT_LINE_END_STEPS;
    if (TT_REANCHOR && (new_mark || line_end) && !(c->rot_state > 0 && c->seg == c->rot_k)) {
        if (new_mark && c->next_node < TT_N_NODES)
            localise_at_mark(c);
        else if (line_end)
            localise_at_line_end(c);
    }
    c->was_mark = seen_mark;
    pg = c->state == TT_FREE ? TT_W_FREE_SUM : c->state == TT_OBSTRUCTED ? TT_W_OBSTRUCTED_SUM : TT_W_LOST_SUM;
    pl = c->state == TT_FREE ? TT_W_FREE_LINE : c->state == TT_OBSTRUCTED ? TT_W_OBSTRUCTED_LINE : TT_W_LOST_LINE;
    command(c, c->ds, pg, pl);
    approach(c);
    if (TT_RECOVERY)  /* a node mark under the sensors is on the track: it ends a search, as in step.py */
        recover(c, done, !floor, c->ds);
    if (TT_STALL_STEPS > 0 && !done && c->state == TT_FREE &&
        (c->still_l >= TT_STALL_STEPS || c->still_r >= TT_STALL_STEPS))
        c->state = TT_STALLED;
    if (c->state != TT_FREE && TT_STOP_ON_ALERT) {
        c->outcome = TT_ALERT;
        c->duty_l = c->duty_r = 0;  /* the commands stay as computed, for the record */
        return;
    }
    c->outcome = done ? TT_DONE : TT_RUNNING;
    speed_loops(c);
}
