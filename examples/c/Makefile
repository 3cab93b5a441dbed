# The paper's adaptive controller in C on a cablesim robot, over cablesim's own C loop.
#   make run                        build, run the scenario, write $(BUILD)/closed_loop.csv
#   make BUILD=/tmp/x run           the same, building elsewhere
#   make ROBOT=/path/robot.h run    another robot: a header from `cablesim export c`
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -Wpedantic
LDFLAGS ?=
GENERATED := ../../generated/c
LOOP := ../../cablesim/native/csrc
BUILD ?= build
ROBOT ?= default_robot.h

.PHONY: all run clean
all: $(BUILD)/closed_loop

$(BUILD)/closed_loop: closed_loop.c $(ROBOT) $(GENERATED)/cablesim.c $(GENERATED)/cablesim.h \
		$(wildcard $(LOOP)/*.c $(LOOP)/*.h)
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -DROBOT_HEADER='"$(abspath $(ROBOT))"' -I$(GENERATED) -I$(LOOP) closed_loop.c \
		$(GENERATED)/cablesim.c $(wildcard $(LOOP)/*.c) -o $@ $(LDFLAGS) -lm

run: $(BUILD)/closed_loop
	$(BUILD)/closed_loop $(BUILD)/closed_loop.csv

clean:
	rm -rf $(BUILD)
