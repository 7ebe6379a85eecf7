/* The ASURO's hardware, in the shape of AsuroLib's API (written for topotrack; not AsuroLib).
 *
 * Pins (the ASURO schematic): motors PWM on OC1A (PB1, left) and OC1B (PB2, right), Timer1 8-bit
 * phase-correct PWM; direction PD4/PD5 (left) and PB4/PB5 (right). Line phototransistors T9/T10
 * on ADC3 (left) and ADC2 (right) under the front LED (PD6); odometry phototransistors on ADC1
 * (left) and ADC0 (right) under the odometry LED (PD7); the six bump switches as a resistor ladder
 * on ADC4, powered from PD3; the status LED green on PB0, red on PD2. Built with ASURO_IR_SERIAL, the
 * IR transmitter (OC2 on PB3 and TXD) sends at 2400 baud and Timer0 gives the millisecond tick.
 */
#ifndef ASURO_H
#define ASURO_H

#include <stdint.h>

#define FWD 1
#define RWD 2
#define BREAK 3
#define FREE 0

#define OFF 0
#define GREEN 1
#define RED 2
#define YELLOW 3

void Init(void);
void MotorDir(uint8_t left, uint8_t right);
void MotorSpeed(uint8_t left, uint8_t right);
/* the two line readings, 0 (dark) ... 255 (bright): data[0] left, data[1] right */
void LineData(uint8_t data[2]);
/* the two odometry phototransistors' last raw readings (10 bit): data[0] left, data[1] right */
void OdometryData(uint16_t data[2]);
/* encoder ticks counted since Init, signed by each motor's direction */
void EncoderCounts(int32_t *left, int32_t *right);
/* the closed switches: bit k is K(k+1) */
uint8_t PollSwitch(void);
void StatusLED(uint8_t color);
/* milliseconds since Init */
uint32_t Gettime(void);
/* wait for the next millisecond tick and the sensors' conversions it starts; returns the ticks
 * missed (0: on time) */
uint8_t WaitTick(void);
/* has the next tick come already (the step took more than its millisecond)? */
uint8_t TickPending(void);

#ifdef ASURO_IR_SERIAL
/* send `length` bytes over the IR link (2400 baud, 8N1), waiting for each to leave */
void SerWrite(const char *text, uint8_t length);
#endif

#endif
