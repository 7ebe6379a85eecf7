/* topotrack's sensor check for the ASURO: every 250 ms, one line over the IR link (2400 baud, 8N1)
 * with what the sensors read, for `topotrack calibrate --sensor-log`:
 *
 *     S <ms> <line left> <line right> <odometry left> <odometry right> <ticks left> <ticks right> <switches>
 *
 * line readings 0 (dark) ... 255 (bright) as the driving firmware reads them, the odometry
 * phototransistors' raw 10-bit readings, the ticks counted since the start (each wheel turned by hand
 * counts up, whichever way), the closed bump switches (bit k is K(k+1)). The status LED is green, and
 * yellow while a switch is closed. The motors stay off. */
#include <stdlib.h>

#include "asuro.h"

#define PERIOD_MS 250

static char text[72];
static uint8_t used;

static void put(const char *s)
{
    while (*s && used < sizeof text - 1)
        text[used++] = *s++;
}

static void number(int32_t v)
{
    char digits[12];
    put(" ");
    put(ltoa(v, digits, 10));
}

int main(void)
{
    static const char header[] = "# topotrack sensor check 1: S ms line_left line_right odo_left odo_right "
                                 "ticks_left ticks_right switches\r\n";
    uint32_t next = PERIOD_MS;
    Init();
    MotorSpeed(0, 0);
    MotorDir(FREE, FREE);
    StatusLED(GREEN);
    SerWrite(header, sizeof header - 1);
    for (;;) {
        uint8_t line[2], switches;
        uint16_t odo[2];
        int32_t left, right;
        WaitTick();
        if ((int32_t)(Gettime() - next) < 0)
            continue;
        next += PERIOD_MS;
        LineData(line);
        OdometryData(odo);
        EncoderCounts(&left, &right);
        switches = PollSwitch();
        StatusLED(switches ? YELLOW : GREEN);
        used = 0;
        put("S");
        number((int32_t)Gettime());
        number(line[0]);
        number(line[1]);
        number(odo[0]);
        number(odo[1]);
        number(left);
        number(right);
        number(switches);
        put("\r\n");
        SerWrite(text, used);
    }
}
