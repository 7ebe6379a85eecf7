/* topotrack on the ASURO: drive the plan of tt_plan.c with the schema controller, one step a
 * millisecond. The status LED is green while driving, yellow at the goal, red on an alert (a bump
 * switch, the line lost, a wheel stalled), when the motors stop and stay off. */
#include <avr/io.h>
#include <stdlib.h>

#include "asuro.h"
#include "tt_controller.h"

/* the controller's state; its first fields are its outputs, which the simulated chip's harness reads
 * after each millisecond (topotrack.firmware.hil) */
tt_ctl tt_state;
volatile uint16_t tt_overruns; /* steps that ended after the next tick: over their millisecond */
volatile uint32_t tt_steps;    /* steps run */
volatile uint8_t tt_busy_max;  /* the longest step, in Timer0 counts (64 cycles, 8 us) */
volatile uint32_t tt_busy_sum; /* all steps' */

static uint8_t direction(int16_t duty) { return duty > 0 ? FWD : (duty < 0 ? RWD : BREAK); }

int main(void)
{
    tt_input in;
    uint8_t line[2];
    Init();
    TCCR0 = (1 << CS01) | (1 << CS00);  /* Timer0 counts 64 cycles: the steps' stopwatch */
    tt_init(&tt_state);
    StatusLED(GREEN);
    for (;;) {
        uint8_t t0, busy;
        WaitTick();
        t0 = TCNT0;
        LineData(line);
        in.read_left = line[0];
        in.read_right = line[1];
        in.switches = PollSwitch();
        EncoderCounts(&in.tick_left, &in.tick_right);
        tt_step(&tt_state, &in);
        MotorDir(direction(tt_state.duty_l), direction(tt_state.duty_r));
        MotorSpeed((uint8_t)abs(tt_state.duty_l), (uint8_t)abs(tt_state.duty_r));
        StatusLED(tt_state.outcome == TT_ALERT ? RED : (tt_state.outcome == TT_DONE ? YELLOW : GREEN));
        tt_steps++;
        if (TickPending())
            tt_overruns++;
        busy = (uint8_t)(TCNT0 - t0);
        if (busy > tt_busy_max)
            tt_busy_max = busy;
        tt_busy_sum += busy;
    }
}
