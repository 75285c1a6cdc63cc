# make -C firmware       -> build/robot.hex, build/robot.cod, build/robot.lst
# make -C firmware check -> also checks that way_table.inc matches rf_table.json
#
# gpasm has no "warnings are errors" switch, so its output is kept in build/gpasm.log and the
# build fails on any Warning or Message in it. The one message silenced in the source is 302
# (bank reminder, see robot.asm); nothing else is.
GPASM   ?= gpasm
PYTHON  ?= python3
BUILD   := build

.PHONY: all check clean table

all: $(BUILD)/robot.hex

$(BUILD)/robot.hex: robot.asm way_table.inc Makefile
	@mkdir -p $(BUILD)
	@$(GPASM) -w 0 -o $(BUILD)/robot.hex robot.asm > $(BUILD)/gpasm.log 2>&1; \
	  rc=$$?; cat $(BUILD)/gpasm.log; \
	  if [ $$rc -ne 0 ]; then rm -f $(BUILD)/robot.hex; echo "firmware: gpasm failed" >&2; exit 1; fi; \
	  if grep -q -E '(Warning|Message)' $(BUILD)/gpasm.log; then \
	    rm -f $(BUILD)/robot.hex; echo "firmware: gpasm warnings are errors here" >&2; exit 1; fi
	@echo "firmware: built $(BUILD)/robot.hex"

check: all
	$(PYTHON) gen_way_table.py --check

table:
	$(PYTHON) gen_way_table.py

clean:
	rm -rf $(BUILD)
