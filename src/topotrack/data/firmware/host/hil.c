/* The simulated chip of topotrack's hardware-in-the-loop runs: an ATmega8 in libsimavr, driven a
 * millisecond at a time by topotrack's robot model (topotrack.firmware.hil), which writes the
 * sensors' voltages into the ADC and reads the motor outputs (OCR1A, OCR1B and the direction
 * pins: simavr 1.6 does not model Timer1's 8-bit phase-correct PWM waveform) and the firmware's
 * report from its RAM. Built as a shared library and loaded with ctypes. */
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"

/* simavr's own sleep callback waits in real time, to pace the chip to the wall clock; here the
 * chip runs as fast as it can (a sleeping chip skips to its next event). */
static void no_wait(avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long;
}

/* simavr's messages (e.g. "Loaded 6188 .text") would go to stdout, which is the JSON's */
static void quiet(avr_t *avr, const int level, const char *format, va_list ap)
{
    (void)avr;
    (void)level;
    (void)format;
    (void)ap;
}

void *hil_open(const char *elf_path, uint32_t frequency_hz, uint32_t avcc_mv)
{
    elf_firmware_t fw;
    avr_t *avr;
    int saved, devnull;
    avr_global_logger_set(quiet);
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf_path, &fw) != 0)
        return NULL;
    /* libsimavr printf()s a line for a port the ATmega8 lacks; stdout carries the run's JSON */
    fflush(stdout);
    saved = dup(1);
    devnull = open("/dev/null", O_WRONLY);
    if (saved >= 0 && devnull >= 0)
        dup2(devnull, 1);
    avr = avr_make_mcu_by_name("atmega8");
    if (avr)
        avr_init(avr);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, 1);
        close(saved);
    }
    if (devnull >= 0)
        close(devnull);
    if (!avr)
        return NULL;
    avr_load_firmware(avr, &fw);
    avr->frequency = frequency_hz;
    avr->vcc = avr->avcc = avr->aref = avcc_mv;
    avr->log = 0;
    avr->sleep = no_wait;
    return avr;
}

/* Run the chip for `cycles` clock cycles; returns simavr's cpu state (cpu_Done, cpu_Crashed: stopped). */
int hil_run(void *h, uint64_t cycles)
{
    avr_t *avr = h;
    avr_cycle_count_t end = avr->cycle + cycles;
    int state = cpu_Running;
    while (avr->cycle < end) {
        state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed)
            break;
    }
    return state;
}

/* Set ADC channel `channel`'s input to `millivolts`. */
void hil_adc(void *h, int channel, uint32_t millivolts)
{
    avr_raise_irq(avr_io_getirq((avr_t *)h, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + channel), millivolts);
}

/* Copy `n` bytes of the chip's data space from `address` (I/O registers at 0x20...,
 * RAM from 0x60). */
void hil_peek(void *h, uint16_t address, uint8_t *out, uint16_t n)
{
    memcpy(out, ((avr_t *)h)->data + address, n);
}

/* One step of the loop: set the five ADC inputs (millivolts, channels 0 ... 4), run `cycles`, then
 * copy `n` bytes from `address` (the firmware's state) into `state` and the motor outputs into
 * `io`: OCR1AL, OCR1BL, PORTB, PORTD. Returns simavr's cpu state. */
int hil_step(void *h, const uint32_t *millivolts, uint64_t cycles, uint16_t address, uint8_t *state, uint16_t n,
             uint8_t *io)
{
    avr_t *avr = h;
    int channel, cpu;
    for (channel = 0; channel < 5; channel++)
        hil_adc(h, channel, millivolts[channel]);
    cpu = hil_run(h, cycles);
    memcpy(state, avr->data + address, n);
    io[0] = avr->data[0x4A]; /* OCR1AL */
    io[1] = avr->data[0x48]; /* OCR1BL */
    io[2] = avr->data[0x38]; /* PORTB */
    io[3] = avr->data[0x32]; /* PORTD */
    return cpu;
}

/* The program counter (a byte address), to profile the firmware instruction by instruction. */
uint32_t hil_pc(void *h) { return ((avr_t *)h)->pc; }

uint64_t hil_cycle(void *h) { return ((avr_t *)h)->cycle; }

void hil_close(void *h) { avr_terminate((avr_t *)h); }

/* What the chip's UART sent (the sensor check's IR link), kept until read; one chip at a time. */
static uint8_t uart_bytes[1 << 16];
static uint32_t uart_count;

static void uart_sent(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (uart_count < sizeof uart_bytes)
        uart_bytes[uart_count++] = (uint8_t)value;
}

/* Catch what UART 0 sends from now on; simavr's own echo to the console and its real-time sleep while
 * the firmware polls the UART are turned off. */
void hil_uart_capture(void *h)
{
    avr_t *avr = h;
    uint32_t flags = 0;
    uart_count = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_sent, NULL);
}

/* Copy up to `n` bytes the UART sent into `out` and forget them; returns how many. */
uint32_t hil_uart_read(void *h, uint8_t *out, uint32_t n)
{
    (void)h;
    if (n > uart_count)
        n = uart_count;
    memcpy(out, uart_bytes, n);
    memmove(uart_bytes, uart_bytes + n, uart_count - n);
    uart_count -= n;
    return n;
}
