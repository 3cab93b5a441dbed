# The paper's adaptive controller in C on the default robot, over cablesim's own C loop.
#   make run                 build, run the 10 s scenario, write $(BUILD)/closed_loop.csv
#   make BUILD=/tmp/x run    the same, building elsewhere
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -Wpedantic
GENERATED := ../../generated/c
LOOP := ../../cablesim/csrc
BUILD ?= build

.PHONY: all run clean
all: $(BUILD)/closed_loop

$(BUILD)/closed_loop: closed_loop.c default_robot.h $(GENERATED)/cablesim.c $(GENERATED)/cablesim.h \
		$(wildcard $(LOOP)/*.c $(LOOP)/*.h)
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -I$(GENERATED) -I$(LOOP) closed_loop.c $(GENERATED)/cablesim.c $(wildcard $(LOOP)/*.c) \
		-o $@ -lm

run: $(BUILD)/closed_loop
	$(BUILD)/closed_loop $(BUILD)/closed_loop.csv

clean:
	rm -rf $(BUILD)
