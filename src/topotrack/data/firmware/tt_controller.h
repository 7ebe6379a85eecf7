/* topotrack's schema controller, for the ASURO's ATmega8 and for the host.
 *
 * One step a millisecond, the same sequence as topotrack's simulated controller
 * (simulation/kernel/step.py): perception (floor, node marks, bump switches, the state), the
 * line offset dS through the calibration table, the planned segment by the odometry (rotations
 * in place closed on the line), localisation at node marks, the weighted sum of follow-goal and
 * follow-line (thesis eq. 3.15-3.19), the goal approach, the lost-line search, the stall alert and
 * the wheel-speed PI loops on the encoders.
 *
 * Integer arithmetic throughout (the ATmega8 has no floating point, and its float library would
 * not leave room for the plan): speeds in 1e-7 m/s, dS in 2^-20 m, odometry in Q12 encoder ticks
 * (1/4096 of a tick of wheel travel, |left| + |right| as the simulator counts it), rotation angles
 * in ticks of wheel-travel difference (angle * l / tick), duties in PWM steps (-255 ... 255).
 * Products with real coefficients are taken as the high word of a 64-bit product (mulhi), which
 * keeps them within 1e-7 of the simulator's double precision.
 */
#ifndef TT_CONTROLLER_H
#define TT_CONTROLLER_H

#include <stdint.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
#define TT_ROM PROGMEM
#define TT_RD_U8(p) pgm_read_byte(p)
#define TT_RD_U16(p) pgm_read_word(p)
#define TT_RD_I16(p) ((int16_t)pgm_read_word(p))
#define TT_RD_I32(p) ((int32_t)pgm_read_dword(p))
#else
#define TT_ROM
#define TT_RD_U8(p) (*(p))
#define TT_RD_U16(p) (*(p))
#define TT_RD_I16(p) (*(p))
#define TT_RD_I32(p) (*(p))
#endif

/* robot states (the simulator's perception.FREE ...) and outcomes */
enum { TT_FREE = 0, TT_OBSTRUCTED = 1, TT_LOST = 2, TT_STALLED = 3 };
enum { TT_RUNNING = 0, TT_DONE = 1, TT_ALERT = 2 };

/* One millisecond's inputs: the two line readings (0 dark ... 255 bright), the closed bump
 * switches (bit k = switch K(k+1)) and the encoder counts (signed, whole ticks since the start). */
typedef struct {
    uint8_t read_left, read_right, switches;
    int32_t tick_left, tick_right;
} tt_input;

/* The controller's state. Its first fields are the outputs, in this order: the simulated chip's
 * harness reads them from RAM (topotrack.firmware.hil, HEAD_FORMAT). */
typedef struct {
    int32_t vc_l, vc_r;               /* commanded wheel speeds [1e-7 m/s] */
    int32_t ds;                       /* the line offset dS [2^-20 m], left positive */
    int16_t seg;                      /* the planned segment (TT_N_SEG: the plan is done) */
    int16_t duty_l, duty_r;           /* PWM duty, signed by direction */
    uint8_t state, outcome;           /* TT_FREE ..., TT_RUNNING ... */
    /* odometry and the plan */
    int32_t odo, odo_anchor;          /* Q12 ticks */
    int32_t tick_l, tick_r;           /* encoder counts at the last step */
    int16_t last_seg;                 /* the segment at the last step */
    int16_t ref_k;                    /* end_at() cache: segment ref_k ends at ref_end + 128 */
    int32_t ref_end;
    uint8_t next_node, was_mark, started;
    int16_t n_lost, still_l, still_r;
    /* a rotation in place closed on the line */
    int16_t rot_k;
    uint8_t rot_state;
    int32_t rot_tl0, rot_tr0;
    /* the lost-line search */
    uint8_t phase, n_search;
    int32_t s_tl0, s_tr0, odo_start, back_q, odo_seen, turned_found;
    /* wheel-speed loops: the encoder counts of the last periods, integrators, last errors */
    uint8_t pid_left, hist_pos;
    int32_t hist[2][8];
    int32_t integ_l, integ_r, err_l, err_r, ki_integ_l, ki_integ_r;
} tt_ctl;

void tt_init(tt_ctl *c);
void tt_step(tt_ctl *c, const tt_input *in);
/* For the host build's tests: the size of the state, to allocate it from Python. */
uint16_t tt_state_size(void);

#endif
