# The ASURO firmware topotrack generated. `make` builds topotrack.hex for the ATmega8 at 8 MHz
# (avr-gcc -mmcu=atmega8 -Os) and prints its size; `make flash` writes it with avrdude (set
# PROGRAMMER and PORT, e.g. make flash PROGRAMMER=stk500v2 PORT=/dev/ttyUSB0; an ASURO with its
# IR bootloader takes topotrack.hex through the ASURO flash tool instead).
MCU = atmega8
F_CPU = 8000000UL
CC = avr-gcc
OBJCOPY = avr-objcopy
SIZE = avr-size
PROGRAMMER ?= stk500v2
PORT ?= /dev/ttyUSB0
CFLAGS = -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -std=c99 -Wall -Wextra -Werror -ffunction-sections -fdata-sections -flto \
         -fshort-enums -mcall-prologues
LDFLAGS = -mmcu=$(MCU) -flto -mrelax -Wl,--gc-sections
SOURCES = main.c asuro.c tt_controller.c tt_plan.c
HEADERS = asuro.h tt_controller.h tt_plan.h

all: topotrack.hex
	$(SIZE) topotrack.elf

topotrack.elf: $(SOURCES) $(HEADERS)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(SOURCES)

topotrack.hex: topotrack.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

flash: topotrack.hex
	avrdude -p m8 -c $(PROGRAMMER) -P $(PORT) -U flash:w:topotrack.hex:i

clean:
	rm -f topotrack.elf topotrack.hex

.PHONY: all flash clean
