/* The ASURO's hardware layer (see asuro.h). Timer2 ticks at 1 kHz; each tick starts one round of
 * the ADC over its five channels, converted in turn from the ADC interrupt (5 x 13 ADC clocks at
 * 500 kHz: 130 us, leaving the step 7000 cycles of its millisecond); the odometry channels count a
 * tick at each light/dark change, with hysteresis, signed by the motor's direction (a sector passes
 * in 10 ms or more: 1 kHz sampling sees each).
 * Between interrupts the chip sleeps (idle mode: timers and ADC run). */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "asuro.h"
#include "tt_plan.h"

#define CH_LINE_LEFT 3
#define CH_LINE_RIGHT 2
#define CH_ODO_LEFT 1
#define CH_ODO_RIGHT 0
#define CH_SWITCH 4

static const uint8_t channels[5] = {CH_LINE_LEFT, CH_LINE_RIGHT, CH_ODO_LEFT, CH_ODO_RIGHT, CH_SWITCH};
static volatile uint16_t raw[5];
static volatile int32_t ticks[2];
static volatile uint8_t level[2];
static volatile int8_t dir[2] = {1, 1};
volatile uint32_t asuro_ms; /* milliseconds since Init (the harness watches it to find the tick) */
static volatile uint8_t pending, converted;
static volatile uint8_t which;

/* start converting channel k (a macro: a call from the interrupts would make them save every register) */
#define convert(k)                                \
    do {                                          \
        ADMUX = (1 << REFS0) | channels[(k)];     \
        ADCSRA |= (1 << ADSC);                    \
    } while (0)

/* the millisecond tick: count it, start the ADC's round over the five channels */
#define tick()          \
    do {                \
        asuro_ms++;     \
        pending++;      \
        converted = 0;  \
        which = 0;      \
        convert(0);     \
    } while (0)

#ifdef ASURO_IR_SERIAL
/* With the IR link Timer2 makes the IR carrier, so Timer0 ticks: 8 MHz / 64 = 125 kHz, reloaded to
 * overflow after 125 counts (adding to TCNT0 keeps the period whatever the interrupt's latency). */
ISR(TIMER0_OVF_vect)
{
    TCNT0 += 131;
    tick();
}
#else
ISR(TIMER2_COMP_vect)
{
    tick();
}
#endif

ISR(ADC_vect)
{
    uint16_t v = ADCW;
    raw[which] = v;
    if (which == 2 || which == 3) {  /* odometry: a tick at each change, with hysteresis */
        uint8_t w = which - 2;
        uint8_t now = v > TT_ODO_HIGH ? 1 : (v < TT_ODO_LOW ? 0 : level[w]);
        if (now != level[w]) {
            level[w] = now;
            ticks[w] += dir[w];
        }
    }
    if (which == 4) {
        converted = 1;
    } else {
        which++;
        convert(which);
    }
}

void Init(void)
{
    DDRB = (1 << PB0) | (1 << PB1) | (1 << PB2) | (1 << PB4) | (1 << PB5);
    DDRD = (1 << PD2) | (1 << PD3) | (1 << PD4) | (1 << PD5) | (1 << PD6) | (1 << PD7);
    PORTD = (1 << PD3) | (1 << PD6) | (1 << PD7);  /* switch ladder, line LED, odometry LED on */
    TCCR1A = (1 << COM1A1) | (1 << COM1B1) | (1 << WGM10);  /* 8-bit phase-correct PWM */
    TCCR1B = (1 << CS11);
    OCR1A = OCR1B = 0;
#ifdef ASURO_IR_SERIAL
    /* The IR transmitter: the IR LED sits between OC2 (PB3) and TXD (PD1) and lights while TXD is
     * low (a start bit, a 0) and PB3 high, so OC2 toggles at 72 kHz in CTC mode (8 MHz / 111): a 36 kHz
     * carrier, the band of the receiver of the ASURO's IR transceiver. 2400 baud, 8N1 (UCSRC's reset
     * value): UBRR = 8 MHz / (16 * 2400) - 1 = 207. */
    DDRB |= (1 << PB3);
    TCCR2 = (1 << WGM21) | (1 << COM20) | (1 << CS20);
    OCR2 = 110;
    TCCR0 = (1 << CS01) | (1 << CS00);
    TCNT0 = 131;
    TIMSK |= (1 << TOIE0);
    UBRRH = 0;
    UBRRL = 207;
    UCSRB = (1 << TXEN);
#else
    TCCR2 = (1 << WGM21) | (1 << CS22);  /* CTC, 8 MHz / 64 */
    OCR2 = 124;                          /* 125 kHz / 125 = 1 kHz */
    TIMSK |= (1 << OCIE2);
#endif
    ADCSRA = (1 << ADEN) | (1 << ADIE) | (1 << ADPS2);  /* 8 MHz / 16: 8 bits are all the readings need */
    set_sleep_mode(SLEEP_MODE_IDLE);
    sei();
}

static void dir_bits(volatile uint8_t *port, uint8_t a, uint8_t b, uint8_t d)
{
    uint8_t v = *port & (uint8_t)~((1 << a) | (1 << b));
    if (d == FWD)
        v |= 1 << a;
    else if (d == RWD)
        v |= 1 << b;
    else if (d == BREAK)
        v |= (1 << a) | (1 << b);
    *port = v;
}

void MotorDir(uint8_t left, uint8_t right)
{
    dir_bits(&PORTD, PD4, PD5, left);
    dir_bits(&PORTB, PB4, PB5, right);
    if (left == FWD || left == RWD)
        dir[0] = left == FWD ? 1 : -1;
    if (right == FWD || right == RWD)
        dir[1] = right == FWD ? 1 : -1;
}

void MotorSpeed(uint8_t left, uint8_t right)
{
    OCR1A = left;
    OCR1B = right;
}

void LineData(uint8_t data[2])
{
    cli();
    data[0] = (uint8_t)(raw[0] >> 2);
    data[1] = (uint8_t)(raw[1] >> 2);
    sei();
}

void OdometryData(uint16_t data[2])
{
    cli();
    data[0] = raw[2];
    data[1] = raw[3];
    sei();
}

void EncoderCounts(int32_t *left, int32_t *right)
{
    cli();
    *left = ticks[0];
    *right = ticks[1];
    sei();
}

/* The ladder: closed switch k adds a conductance 2^k G to ground against a pull-up of 63 G, so the
 * ADC reads 1024 m / (m + 63) for the mask m (0 ... 63), which this inverts. */
uint8_t PollSwitch(void)
{
    uint16_t v;
    cli();
    v = raw[4];
    sei();
    if (v < 8)
        return 0;  /* no switch closed (mask 1 reads 16 counts) */
    if (v >= 1023)
        return 63;
    return (uint8_t)((uint16_t)(63u * v + (1024u - v) / 2) / (uint16_t)(1024u - v));  /* 16 bits suffice */
}

void StatusLED(uint8_t color)
{
    PORTB = (PORTB & (uint8_t)~(1 << PB0)) | ((color & GREEN) ? (1 << PB0) : 0);
    PORTD = (PORTD & (uint8_t)~(1 << PD2)) | ((color & RED) ? (1 << PD2) : 0);
}

uint32_t Gettime(void)
{
    uint32_t t;
    cli();
    t = asuro_ms;
    sei();
    return t;
}

/* sleep until `flag` is set by an interrupt (the flag is tested with interrupts off, and sei takes
 * effect after the sleep instruction, so no interrupt slips between the test and the sleep) */
static void sleep_until(volatile uint8_t *flag)
{
    cli();
    while (!*flag) {
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
        cli();
    }
    sei();
}

uint8_t TickPending(void) { return pending; }

uint8_t WaitTick(void)
{
    uint8_t missed;
    sleep_until(&pending);
    sleep_until(&converted);
    cli();
    missed = pending - 1;
    pending = 0;
    sei();
    return missed;
}

#ifdef ASURO_IR_SERIAL
void SerWrite(const char *text, uint8_t length)
{
    uint8_t k;
    for (k = 0; k < length; k++) {
        while (!(UCSRA & (1 << UDRE)))
            ;
        UDR = (uint8_t)text[k];
    }
}
#endif
