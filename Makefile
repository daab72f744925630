# xytable: build, test, bench, and the thesis' pipeline (make iteration1 / iteration2 /
# iteration3 / all / report) on the default plant. Every stage is one xytable command that
# reads and writes files, so Make reruns exactly what changed: touching the plant reruns
# everything, touching a weights spec reruns the design onwards.
CARGO ?= cargo
PLANT ?= examples/xytable.json
# The pipeline's warnings: `brief` prints the warnings that are expected where they arise
# (residual tests of friction-laden records, loose weight fits, …) once per stage as a
# note; `make … XYTABLE_WARNINGS=all` prints every one. Artifacts record all of them either way.
XYTABLE_WARNINGS ?= brief
export XYTABLE_WARNINGS
BIN := target/release/xytable
RUNS := runs
CAMPAIGNS := examples/campaigns
# Order of the low-order models. The thesis' 4 cannot follow the 25/25 ARX model within Δn
# at the soft springs' torsion mode (0–84 % of the grid below 20 rad/s in 9 of the 22 x
# experiments); 6 does in all 22 (examples/ident_campaign.rs, XYTABLE_ORDER=6).
LOW_ORDER ?= 6
# Decimation of the identification data per axis (identify --decimate). x: the thesis' 2
# (50 Hz). y: none. The design is in s through the inverse Tustin map of the model and the
# controller is delivered at 0.01 s by Tustin; the two maps agree only where the model's
# sample time is the controller's. At 50 Hz the y loop's belt mode (68 rad/s) lands 13 %
# higher in the design's frequency axis than where the 100 Hz controller acts on it, and an
# iteration-2 y design built that way destabilised it (|z| = 1.017 at 64 rad/s, linearised);
# at 100 Hz the maps cancel exactly. For x the torsion mode (24 rad/s) moves 1.5 %.
DECIMATE_X ?= 1
DECIMATE_Y ?= 1
# The identification signal of the campaigns (examples/campaigns/ident-<axis>.json):
# `legs`, legs of one direction at two speeds, with the regression rows near the
# reversals left out (identify --exclude-reversals, below this velocity in m/s). Coulomb
# friction is a force of fixed sign inside a leg, so the models describe the friction-free
# loop that the linearised checks judge; the thesis' block signal reverses every few
# hundred ms, and the friction damps the torsion mode in the data (|Ĝ| 0.58 against 2.50
# friction-free at k = 4.6 kN/m, y = +0.25 m).
IDENT := legs
REVERSAL_V ?= 0.05
# Every x model's bound also holds the distance between the high-order models of its two
# records, the estimation and the validation run (identify --realisation-spread): with it
# the bound covers the friction-free x loop on ≥ 95 % of the grid below 60 rad/s in every
# fixed-y experiment of the default plant (96.4 %; 93.6 % without, the torsion mode at
# k = 4.6 kN/m, y = −0.125 m uncovered). The y models are covered without it (100 %), and
# with it a y design of a heavier head hunts at rest: `SPREAD_X=` leaves it out for x too.
SPREAD_X ?= --realisation-spread
# The frequency grid of the models, the bound and the weights (identify
# --points-per-decade).
POINTS_PER_DECADE ?= 50
# The first loop's friction compensation: `identified` (iteration 0 estimates each axis'
# friction from the friction campaigns, `xytable friction`, and every later stage runs the
# first loop with the compensation law of runs/iteration0/friction_<axis>.json) or `thesis`
# (the plant file's constant 30 N / 6 N).
FRICTION ?= identified
# The share of the identified Coulomb level the first loop compensates (xytable friction
# --compensate).
COMPENSATE ?= 0.9
# The first loops' measurement: each axis' PD acts on (1 − α) camera + α motor encoder
# (x_m and enc_r_x, y_m and enc_y), α = ENCODER_WEIGHT_X and ENCODER_WEIGHT_Y: the thesis'
# recommendation for x (chapter 6, after [Gerwen 1990]: 40 % motor, 60 % end-effector), the
# same for y. The camera's frame latency inside the thesis' camera-only PD leaves x with a
# barely damped torsion mode (least linearised damping 0.0215 on the default plant, unstable
# on three plants of the family; 0.0727 at α = 0.4, examples/gerwen_blend.rs) and y ringing
# where the head is lighter and the camera a frame later (the default y controllers, kept
# fixed, unstable on such a plant; stable with the blend). Every stage runs on $(MACHINE), the
# plant file with these weights (`xytable plant --encoder-weight-x/-y`; a plant with its
# encoders off keeps the camera alone, with a warning). ENCODER_WEIGHT_X=0
# ENCODER_WEIGHT_Y=0 runs the thesis' first loops; an empty value keeps the plant file's own.
ENCODER_WEIGHT_X ?= 0.4
ENCODER_WEIGHT_Y ?= 0.4
BLEND := $(if $(strip $(ENCODER_WEIGHT_X)),--encoder-weight-x $(ENCODER_WEIGHT_X)) \
  $(if $(strip $(ENCODER_WEIGHT_Y)),--encoder-weight-y $(ENCODER_WEIGHT_Y)) \
  $(if $(strip $(ENCODER_WEIGHT_X)$(ENCODER_WEIGHT_Y)),--if-encoders-on)
MACHINE := $(RUNS)/plant.json

.PHONY: build test bench fmt clean-runs clean-stale iteration0 iteration1 iteration2 iteration3 all report report-check export-check
.DELETE_ON_ERROR:

# The machine every stage runs on: the plant file with the first loops' measurement above.
$(MACHINE): $(PLANT) $(BIN)
	mkdir -p $(@D) && $(BIN) plant $(PLANT) $(BLEND) -o $@

build: $(BIN)

$(BIN): Cargo.toml Cargo.lock $(shell find src -name '*.rs')
	$(CARGO) build --release
	@touch $@

# What CI runs (.ci/run): formatting, lints, then the build and all tests. Everything is in
# the release profile, the one `make iteration1` builds the binary in: the dependencies
# (faer's generic code is ~1000x slower unoptimised) are compiled once for both commands.
# `cargo test --release` builds the library, the binary, the tests and the examples; clippy
# checks every target, the benchmark included.
test:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings
	$(CARGO) test --release

bench:
	mkdir -p bench
	XYTABLE_BENCH_OUT=$(CURDIR)/bench/results.md $(CARGO) bench --bench kernels

fmt:
	$(CARGO) fmt --all

.PHONY: fuzz determinism

# Fuzzing (cargo-fuzz, fuzz/ is its own crate): each target for FUZZ_SECONDS, one job, from
# the seeds in fuzz/corpus/<target>/. Needs `cargo install cargo-fuzz`; on stable Rust the
# nightly flags are allowed by RUSTC_BOOTSTRAP. Crashes land in fuzz/artifacts/<target>/.
FUZZ_SECONDS ?= 600
FUZZ_TARGETS := csv_timeseries artifacts tfparse analyze
fuzz:
	cd fuzz && for t in $(FUZZ_TARGETS); do \
	  RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run --sanitizer none $$t -- \
	    -max_total_time=$(FUZZ_SECONDS) -jobs=1 -workers=1 -print_final_stats=1 || exit $$?; \
	done

# Determinism: iteration 1 twice, each time into the same relative folder (the provenance
# records command lines, so the paths must be the same), moved aside to $(DET_DIR)/a and
# $(DET_DIR)/b, then compared file by file. It builds eval.json, which is kept on a negative
# verdict, so everything the iteration writes is compared whatever the verdict.
DET_DIR ?= determinism
DET_RUNS := $(DET_DIR)/runs
determinism: $(BIN)
	rm -rf $(DET_DIR) && mkdir -p $(DET_DIR)
	for run in a b; do \
	  rm -rf $(DET_RUNS); \
	  $(MAKE) --no-print-directory RUNS=$(DET_RUNS) BIN=$(BIN) $(DET_RUNS)/iteration1/eval.json \
	    || exit $$?; \
	  mv $(DET_RUNS) $(DET_DIR)/$$run; \
	done
	diff -r $(DET_DIR)/a $(DET_DIR)/b && \
	  echo "determinism: $$(find $(DET_DIR)/a -type f | wc -l) files identical in $(DET_DIR)/a and $(DET_DIR)/b"

clean-runs:
	rm -rf $(RUNS)

# Weights specs per axis: $(SPECS)/weights-<axis>.json.
SPECS ?= examples

# A failed stage leaves nothing stale behind it: its own output from an earlier run and
# everything built from it (the axis' later stages, the iteration's evaluation and plots,
# the later iterations and the report) are removed, and the stage's exit code is kept.
# $(call AXIS_OUTPUTS,folder,axis): one axis' outputs in pipeline order; a stage's number is
# the index of its first output: data 1, models 2, bound 3, weights 4, design 6, controller 8.
AXIS_OUTPUTS = $(1)/data-$(2) $(1)/models-$(2) $(1)/bound_$(2).json $(1)/weights_$(2).svg \
  $(1)/weights_$(2).json $(1)/design_$(2).svg $(1)/design_$(2).json $(1)/controller_$(2).json
LATER1 := $(RUNS)/iteration2 $(RUNS)/iteration3
LATER2 := $(RUNS)/iteration3
LATER3 :=
# $(call DOWNSTREAM,k): what every stage of iteration k feeds.
DOWNSTREAM = $(RUNS)/iteration$(1)/eval.json $(RUNS)/iteration$(1)/plots $(LATER$(1)) $(RUNS)/report.html
# clean-stale K=k AXIS=axis STAGE=n: removes what a failed stage n of iteration k leaves
# stale (STAGE=99: only what the whole iteration feeds).
clean-stale:
	rm -rf $(wordlist $(STAGE),99,$(call AXIS_OUTPUTS,$(RUNS)/iteration$(K),$(AXIS))) \
	  $(call DOWNSTREAM,$(K))
# $(call ON_FAIL,k,axis,stage number), as `cmd || $(call ON_FAIL,…)`: runs clean-stale in a
# make of its own (through SELF, so that `make -n` does not run the recipe line, with the
# flags reset, so that it needs no job slot) and keeps the command's exit code.
SELF := $(MAKE) -f $(firstword $(MAKEFILE_LIST))
CLEAN_STALE = MAKEFLAGS= $(SELF) -s clean-stale RUNS=$(RUNS) K=$(1) AXIS=$(2) STAGE=$(3)
ON_FAIL = { s=$$?; $(call CLEAN_STALE,$(1),$(2),$(3)); exit $$s; }
# evaluate exits 1 on a negative verdict after writing eval.json: that file is kept.
EVAL_FAIL = { s=$$?; [ $$s -eq 1 ] || { $(call CLEAN_STALE,$(1),x,99); exit $$s; }; }

# Iteration 0: the friction of each axis from first-loop runs with the plant's own
# compensation (examples/campaigns/friction-<axis>.json), and the compensation law the
# later iterations' first loop uses. A failure removes it and everything after it.
IT0 := $(RUNS)/iteration0
ifeq ($(FRICTION),thesis)
COMP_FILES :=
else ifeq ($(FRICTION),identified)
COMP_FILES := $(IT0)/friction_x.json $(IT0)/friction_y.json
else
$(error FRICTION must be identified or thesis, found $(FRICTION))
endif
COMP := $(foreach f,$(COMP_FILES),--compensation $(f))

CLEAN_FROM0 = MAKEFLAGS= $(SELF) -s clean-stale RUNS=$(RUNS) K=1 AXIS=x STAGE=1 && \
  MAKEFLAGS= $(SELF) -s clean-stale RUNS=$(RUNS) K=1 AXIS=y STAGE=1
$(IT0)/data-%/.done: $(BIN) $(MACHINE) $(CAMPAIGNS)/friction-%.json
	rm -rf $(@D) && mkdir -p $(dir $(@D))
	$(BIN) simulate --plant $(MACHINE) --campaign $(CAMPAIGNS)/friction-$*.json --out-dir $(@D) \
	  || { s=$$?; rm -rf $(@D) $(IT0)/friction_$*.json; $(CLEAN_FROM0); exit $$s; }
	touch $@
# One camera sees both axes: the y estimate takes the camera's latency from the x records
# (y's blended first loop leaves it unsure: 2 samples fit its records best, and with the
# camera's 1 its Coulomb level is the truth's).
LATENCY_FROM_y := --latency-from $(IT0)/friction_x.json
$(IT0)/friction_y.json: $(IT0)/friction_x.json
$(IT0)/friction_%.json: $(IT0)/data-%/.done
	$(BIN) friction $(IT0)/data-$*/*.csv --axis $* --compensate $(COMPENSATE) $(LATENCY_FROM_$*) -o $@ \
	  || { s=$$?; $(CLEAN_FROM0); exit $$s; }
iteration0: $(IT0)/friction_x.json $(IT0)/friction_y.json
	@for a in x y; do printf 'iteration0: %s axis: Coulomb friction %.2f N identified; iterations ≥ 1 compensate $(COMPENSATE) of it\n' $$a "$$(sed -n 's/^ *"coulomb_n": \([-0-9.e+]*\).*/\1/p' $(IT0)/friction_$$a.json | head -1)"; done
	@echo "iteration0: the estimates with their 1σ: $(IT0)/friction_x.json, $(IT0)/friction_y.json"

# $(call CLOSE,eval.json): how a pipeline target ends: the closing summary of the iteration
# (xytable summary --detail: the RMS table, the improvement ranges, the stability and margin
# verdicts, the controllers), where the figures and the report are, and the verdict (exit
# 1 when a check fails; evaluate kept eval.json, which records it).
CLOSE = echo && $(BIN) summary $(1) --detail && \
  echo "Figures: $(dir $(1))plots/*.svg, $(dir $(1))weights_x.svg … design_y.svg; all iterations on one page: make report → $(RUNS)/report.html" && \
  { grep -q '"all_checks_passed": true' $(1) || { echo "$(1): the controllers fail the checks listed above (unstable_cases, linear_failures, robust_failures, certificates in $(1))" >&2; exit 1; }; }

# ITERATION(k, previous iteration's folder or empty)
# The robust check of every iteration closes its controller with the first-loop models of
# iteration 1 (the system the delivered controller runs around).

# Iteration 1 identifies the first-loop system (u → a_m); later iterations run the
# identification campaigns with the previous controllers in the loop and identify the
# two-loop system (r → a_m), design for it and combine with the previous controller.
define ITERATION
IT$(1) := $(RUNS)/iteration$(1)
PREV$(1) := $(2)
CTRL_IN$(1) := $(if $(2),$(2)/controller_x.json $(2)/controller_y.json)
SIM_CTRL$(1) := $(if $(2),--controller $(2)/controller_x.json --controller $(2)/controller_y.json)
IN_X$(1) := $(if $(2),r_x,u_x)
IN_Y$(1) := $(if $(2),r_y,u_y)

$$(IT$(1))/data-%/.done: $(BIN) $(MACHINE) $(CAMPAIGNS)/ident-%.json $$(CTRL_IN$(1)) $(COMP_FILES)
	rm -rf $$(@D) && mkdir -p $$(dir $$(@D))
	$(BIN) simulate --plant $(MACHINE) --campaign $(CAMPAIGNS)/ident-$$*.json --out-dir $$(@D) $$(SIM_CTRL$(1)) $(COMP) \
	  || $$(call ON_FAIL,$(1),$$*,1)
	touch $$@

$$(IT$(1))/models-x/.done: $$(IT$(1))/data-x/.done
	rm -rf $$(@D) && mkdir -p $$(@D)
	for f in $$(IT$(1))/data-x/*-$(IDENT).csv; do b=$$$$(basename $$$$f -$(IDENT).csv); \
	  $(BIN) identify $$$$f --validate $$(IT$(1))/data-x/$$$$b-$(IDENT)-reversed.csv --axis x \
	    --input-column $$(IN_X$(1)) --output-column x_m --order $(LOW_ORDER) --decimate $(DECIMATE_X) \
	    --exclude-reversals $(REVERSAL_V) --points-per-decade $(POINTS_PER_DECADE) $(SPREAD_X) -o $$(@D)/$$$$b.json \
	    || $$(call ON_FAIL,$(1),x,2); done
	touch $$@

$$(IT$(1))/models-y/.done: $$(IT$(1))/data-y/.done
	rm -rf $$(@D) && mkdir -p $$(@D)
	for f in $$(IT$(1))/data-y/*-$(IDENT).csv; do b=$$$$(basename $$$$f -$(IDENT).csv); \
	  $(BIN) identify $$$$f --validate $$(IT$(1))/data-y/$$$$b-$(IDENT)-reversed.csv --axis y \
	    --input-column $$(IN_Y$(1)) --output-column y_m --order $(LOW_ORDER) --decimate $(DECIMATE_Y) \
	    --exclude-reversals $(REVERSAL_V) --points-per-decade $(POINTS_PER_DECADE) -o $$(@D)/$$$$b.json \
	    || $$(call ON_FAIL,$(1),y,2); done
	touch $$@

$$(IT$(1))/bound_%.json: $$(IT$(1))/models-%/.done
	$(BIN) bound $$(IT$(1))/models-$$*/*.json --nominal auto -o $$@ || $$(call ON_FAIL,$(1),$$*,3)

# Iterations ≥ 2 identify the two-loop system (r → a_m), which records no actuator model
# TF_u: weights takes iteration 1's |TF_u| through the previous controller instead.
# Iteration 1 gives weights the identified models: the spec's damping_search predicts on
# them what each candidate robust margin does to the resonances' damping (synth::damping)
# and keeps the first that holds.
# Both axes take the camera's latency from the x friction estimate (one camera sees both
# axes; the x records, with the torsion and belt modes moving the end-effector, fix it
# where the stiff y axis's leave it unsure).
$$(IT$(1))/weights_%.json: $$(IT$(1))/bound_%.json $(SPECS)/weights-%.json $(IT0)/friction_x.json $$(if $(2),$(2)/controller_%.json $(RUNS)/iteration1/bound_%.json)
	$(BIN) weights $$< --spec $(SPECS)/weights-$$*.json --svg $$(@:.json=.svg) --reference-delay-from $(IT0)/friction_x.json \
	  $$(if $(2),--previous $(2)/controller_$$*.json --first-loop-bound $(RUNS)/iteration1/bound_$$*.json,$$$$(for f in $$(IT$(1))/models-$$*/*.json; do printf -- '--damping-model %s ' "$$$$f"; done)) -o $$@ \
	  || $$(call ON_FAIL,$(1),$$*,4)

$$(IT$(1))/design_%.json: $$(IT$(1))/bound_%.json $$(IT$(1))/weights_%.json $$(if $(2),$(2)/controller_%.json)
	$(BIN) synthesize --bound $$(IT$(1))/bound_$$*.json --weights $$(IT$(1))/weights_$$*.json \
	  --tune-we $$(if $(2),--previous $(2)/controller_$$*.json) --svg $$(@:.json=.svg) -o $$@ \
	  || $$(call ON_FAIL,$(1),$$*,6)

# The controller records the first loop it was designed around ($(MACHINE)'s): whatever plant
# file simulate, evaluate, robustness or export are given, they run that first loop with it.
$$(IT$(1))/controller_%.json: $$(IT$(1))/design_%.json $(MACHINE)
	$(BIN) reduce $$< --auto --first-loop $(MACHINE) -o $$@ || $$(call ON_FAIL,$(1),$$*,8)

$$(IT$(1))/eval.json: $$(IT$(1))/controller_x.json $$(IT$(1))/controller_y.json $(MACHINE) $(CAMPAIGNS)/test-grid.json $(CAMPAIGNS)/stability-grid.json $(COMP_FILES) $(RUNS)/iteration1/bound_x.json $(RUNS)/iteration1/bound_y.json
	$(BIN) evaluate --plant $(MACHINE) --campaign $(CAMPAIGNS)/test-grid.json $(COMP) \
	  --bound $(RUNS)/iteration1/bound_x.json --bound $(RUNS)/iteration1/bound_y.json \
	  --stability-campaign $(CAMPAIGNS)/stability-grid.json \
	  --controller $$(IT$(1))/controller_x.json --controller $$(IT$(1))/controller_y.json \
	  $$$$(for f in $(RUNS)/iteration1/models-x/*.json $(RUNS)/iteration1/models-y/*.json; do printf -- '--model %s ' "$$$$f"; done) \
	  --plots $$(IT$(1))/plots -o $$@ || $$(call EVAL_FAIL,$(1))

# evaluate exits 1 on a negative stability verdict after writing eval.json, which records it:
# the file is kept (the report shows it) and the iteration target fails on it here.
iteration$(1): $$(IT$(1))/eval.json
	@$$(call CLOSE,$$<)
endef

$(eval $(call ITERATION,1,))
$(eval $(call ITERATION,2,$(RUNS)/iteration1))
$(eval $(call ITERATION,3,$(RUNS)/iteration2))

# Iteration 1 with several measurements (issue 18): the x loop reads the camera and the
# shaft-end encoders (MM_OUTPUTS_X), identified together from the records of iteration 1
# (every run carries the encoder columns; on the same machine, $(MACHINE), with its first
# loop's blend), bounded per channel, weighted per channel (weights-x-mm.json: the x spec,
# each encoder's noise weight, and the damping search designing every candidate with the
# channels, their shares of the column condition allocated, keeping the least growth that
# passes), designed on Fig. 5.4 with a channel per measurement and reduced; the y loop keeps
# iteration 1's camera-only controller. The low order of the
# common-pole models is MM_LOW_ORDER, above the camera-only LOW_ORDER: one set of poles
# serves three outputs, and at order 6 the camera channel's cover is about twice the
# camera-only one (README, "Several measurements"). The eval is side by side with
# iteration 1's in the report (make report-mm).
MM_OUTPUTS_X ?= x_m,enc_r_x,enc_l_x
MM_LOW_ORDER ?= 10
IT1MM := $(RUNS)/iteration1-mm
$(IT1MM)/models-x/.done: $(BIN) $(IT1)/eval.json
	rm -rf $(@D) && mkdir -p $(@D)
	for f in $(IT1)/data-x/*-$(IDENT).csv; do b=$$(basename $$f -$(IDENT).csv); \
	  $(BIN) identify $$f --validate $(IT1)/data-x/$$b-$(IDENT)-reversed.csv --axis x \
	    --input-column u_x --output-column $(MM_OUTPUTS_X) --order $(MM_LOW_ORDER) --decimate $(DECIMATE_X) \
	    --exclude-reversals $(REVERSAL_V) --points-per-decade $(POINTS_PER_DECADE) -o $(@D)/$$b.json || exit $$?; done
	touch $@
$(IT1MM)/bound_x.json: $(IT1MM)/models-x/.done
	$(BIN) bound $(IT1MM)/models-x/*.json --nominal auto -o $@
$(IT1MM)/weights_x.json: $(IT1MM)/bound_x.json $(SPECS)/weights-x-mm.json
	$(BIN) weights $< --spec $(SPECS)/weights-x-mm.json --reference-delay-from $(IT0)/friction_x.json \
	  $$(for f in $(IT1MM)/models-x/*.json; do printf -- '--damping-model %s ' "$$f"; done) -o $@
$(IT1MM)/design_x.json: $(IT1MM)/bound_x.json $(IT1MM)/weights_x.json
	$(BIN) synthesize --bound $(IT1MM)/bound_x.json --weights $(IT1MM)/weights_x.json --tune-we -o $@
$(IT1MM)/controller_x.json: $(IT1MM)/design_x.json $(MACHINE)
	$(BIN) reduce $< --auto --first-loop $(MACHINE) -o $@
$(IT1MM)/controller_y.json: $(IT1)/eval.json
	mkdir -p $(@D) && cp $(IT1)/controller_y.json $@
$(IT1MM)/eval.json: $(IT1MM)/controller_x.json $(IT1MM)/controller_y.json $(MACHINE) $(CAMPAIGNS)/test-grid.json $(CAMPAIGNS)/stability-grid.json
	$(BIN) evaluate --plant $(MACHINE) --campaign $(CAMPAIGNS)/test-grid.json $(COMP) \
	  --bound $(IT1MM)/bound_x.json --bound $(IT1)/bound_y.json \
	  --stability-campaign $(CAMPAIGNS)/stability-grid.json \
	  --controller $(IT1MM)/controller_x.json --controller $(IT1MM)/controller_y.json \
	  $$(for f in $(IT1MM)/models-x/*.json $(IT1)/models-y/*.json; do printf -- '--model %s ' "$$f"; done) \
	  --plots $(IT1MM)/plots -o $@ || { s=$$?; test -f $@ || exit $$s; }
.PHONY: iteration1-mm report-mm
iteration1-mm: $(IT1MM)/eval.json
	@$(call CLOSE,$<)
$(RUNS)/report-mm.html: $(IT1)/eval.json $(IT1MM)/eval.json $(BIN)
	$(BIN) report $(IT1)/eval.json $(IT1MM)/eval.json -o $@ || { s=$$?; rm -f $@; exit $$s; }
report-mm: $(RUNS)/report-mm.html
	@echo "Iteration 1 with the camera alone and with several measurements, side by side: $(RUNS)/report-mm.html"

# The per-axis models are intermediate stamps; keep them so reruns do nothing.
.SECONDARY:

# The report compares the iterations' evaluations (kept even when a verdict is negative).
EVALS := $(RUNS)/iteration1/eval.json $(RUNS)/iteration2/eval.json $(RUNS)/iteration3/eval.json
$(RUNS)/report.html: $(EVALS) $(BIN)
	$(BIN) report $(EVALS) -o $@ || { s=$$?; rm -f $@; exit $$s; }

report: $(RUNS)/report.html
	@echo "The report: $(RUNS)/report.html (open it in a browser; make report-check renders it in headless Chromium)"

# The report rendered in headless Chromium (Debian's `chromium`; not part of CI): fails on a
# console error, a missing or an empty figure; saves a screenshot of the whole page beside it.
report-check: $(RUNS)/report.html
	sh scripts/report-check.sh $(RUNS)/report.html $(RUNS)/report.png

# The exported controllers against the simulator (xytable export; needs a C compiler, CC,
# and fails without one): both axes' iteration-1 laws as C, f64 and f32, and their first
# loops alone, replayed on the test campaign and a clipping step simulated with them
# ($(RUNS)/export/); fails unless every f64 force is the simulator's to 1e-9 N, prints the
# largest f32 error per axis.
export-check: $(BIN) $(MACHINE) $(RUNS)/iteration1/controller_x.json $(RUNS)/iteration1/controller_y.json $(COMP_FILES)
	sh scripts/export-check.sh $(BIN) $(MACHINE) $(CAMPAIGNS)/test-grid.json $(RUNS)/export \
	  $(RUNS)/iteration1/controller_x.json $(RUNS)/iteration1/controller_y.json $(COMP)

# The friction compensation side by side: iteration 1 with the thesis' fixed 30 N / 6 N
# (FRICTION=thesis, into $(RUNS)/friction-thesis/) and with the identified one (iteration 0,
# $(RUNS)/), tabulated in $(RUNS)/friction-compare.md and on one page,
# $(RUNS)/friction-compare.html. Each run's own verdict is in its table row.
.PHONY: friction-compare
FRICTION_THESIS := $(RUNS)/friction-thesis
$(FRICTION_THESIS)/iteration1/eval.json: $(BIN) $(PLANT) $(SPECS)/weights-x.json $(SPECS)/weights-y.json
	-@$(MAKE) --no-print-directory iteration1 FRICTION=thesis RUNS=$(FRICTION_THESIS) > $(FRICTION_THESIS).log 2>&1; \
	  test -f $@ || { echo "friction-compare: the thesis-compensation run stopped before evaluate (see $(FRICTION_THESIS).log)" >&2; exit 1; }
friction-compare: $(FRICTION_THESIS)/iteration1/eval.json $(RUNS)/iteration1/eval.json
	$(BIN) summary $^ --up 2 -o $(RUNS)/friction-compare.md
	$(BIN) report $^ -o $(RUNS)/friction-compare.html

# The plant family (examples/plants/*.json, XY-tables perturbed over the ranges a real
# machine varies in): `make -j2 robustness` re-runs iteration 1 on each plant into
# runs/family/<plant>/ (a failed plant is a row of the table, not a failed target), and
# evaluates the default plant's iteration-1 controllers and compensation, kept fixed, on
# each (runs/family/<plant>/fixed/eval.json); then the two tables runs/family/pipeline.md
# and runs/family/fixed.md.
FAMILY_DIR ?= examples/plants
FAMILY_NAMES := $(notdir $(basename $(wildcard $(FAMILY_DIR)/*.json)))
FAMILY_RUNS := $(RUNS)/family
FAMILY_PIPE := $(FAMILY_NAMES:%=$(FAMILY_RUNS)/%/.pipeline)
FAMILY_FIXED := $(FAMILY_NAMES:%=$(FAMILY_RUNS)/%/fixed/eval.json)
.PHONY: robustness
$(FAMILY_RUNS)/%/.pipeline: $(FAMILY_DIR)/%.json $(BIN) $(SPECS)/weights-x.json $(SPECS)/weights-y.json
	@mkdir -p $(@D)
	-@$(MAKE) --no-print-directory iteration1 PLANT=$< RUNS=$(FAMILY_RUNS)/$* > $(@D)/pipeline.log 2>&1; \
	  echo "$*: iteration 1 exit $$? (log $(@D)/pipeline.log)"
	@touch $@
$(FAMILY_RUNS)/%/fixed/plant.json: $(FAMILY_DIR)/%.json $(BIN)
	@mkdir -p $(@D) && $(BIN) plant $< $(BLEND) -o $@
$(FAMILY_RUNS)/%/fixed/eval.json: $(FAMILY_RUNS)/%/fixed/plant.json $(RUNS)/iteration1/controller_x.json $(RUNS)/iteration1/controller_y.json $(COMP_FILES)
	@mkdir -p $(@D)
	-@$(BIN) evaluate --plant $< --campaign $(CAMPAIGNS)/test-grid.json $(COMP) \
	  --stability-campaign $(CAMPAIGNS)/stability-grid.json \
	  --controller $(RUNS)/iteration1/controller_x.json --controller $(RUNS)/iteration1/controller_y.json \
	  -o $@ > $(@D)/evaluate.log 2>&1; echo "$*: fixed controllers, evaluate exit $$?"
# The multi-measurement pipeline on each plant of the family (`make -j2 robustness-mm`):
# iteration1-mm into runs/family/<plant>/iteration1-mm/ from the records of that plant's
# iteration 1, then the table runs/family/pipeline-mm.md beside runs/family/pipeline.md.
FAMILY_MM := $(FAMILY_NAMES:%=$(FAMILY_RUNS)/%/.pipeline-mm)
$(FAMILY_RUNS)/%/.pipeline-mm: $(FAMILY_RUNS)/%/.pipeline $(SPECS)/weights-x-mm.json
	-@$(MAKE) --no-print-directory iteration1-mm PLANT=$(FAMILY_DIR)/$*.json RUNS=$(FAMILY_RUNS)/$* > $(@D)/pipeline-mm.log 2>&1; \
	  echo "$*: iteration 1-mm exit $$? (log $(@D)/pipeline-mm.log)"
	@touch $@
.PHONY: robustness-mm
robustness-mm: $(FAMILY_MM)
	@echo "== the multi-measurement pipeline re-run on each plant (runs/family/pipeline-mm.md)"
	@$(BIN) summary $(FAMILY_NAMES:%=$(FAMILY_RUNS)/%/iteration1-mm/eval.json) --up 2 --allow-missing -o $(FAMILY_RUNS)/pipeline-mm.md
	@$(BIN) summary $(FAMILY_NAMES:%=$(FAMILY_RUNS)/%/iteration1/eval.json) --up 2 --allow-missing -o $(FAMILY_RUNS)/pipeline.md

robustness: $(FAMILY_PIPE) $(FAMILY_FIXED)
	@echo "== the pipeline re-run on each plant (runs/family/pipeline.md)"
	@$(BIN) summary $(FAMILY_NAMES:%=$(FAMILY_RUNS)/%/iteration1/eval.json) --up 2 --allow-missing -o $(FAMILY_RUNS)/pipeline.md
	@echo "== the default plant's controllers kept fixed (runs/family/fixed.md)"
	@$(BIN) summary $(FAMILY_FIXED) --up 2 --allow-missing -o $(FAMILY_RUNS)/fixed.md
	@echo "robustness: $(words $(FAMILY_NAMES)) plants of $(FAMILY_DIR); the tables above are $(FAMILY_RUNS)/pipeline.md and $(FAMILY_RUNS)/fixed.md, each plant's log in $(FAMILY_RUNS)/<plant>/"

# Monte-Carlo robustness of the iteration-1 controllers and compensation, kept fixed, over
# the perturbation set (examples/perturbations.json): MC_SAMPLES samples in MC_SHARDS shards
# (`make -j2 montecarlo` runs two at once; any batch engine can run the shard commands), then
# merged into $(RUNS)/montecarlo/robust.json with the histogram robust.svg.
MC_SAMPLES ?= 1000
MC_SHARDS ?= 2
MC_SEED ?= 1
MC_PERTURBATIONS ?= examples/perturbations.json
MC_DIR := $(RUNS)/montecarlo
MC_SHARD_FILES := $(foreach i,$(shell seq 0 $$(($(MC_SHARDS) - 1))),$(MC_DIR)/shard-$(i).json)
.PHONY: montecarlo
$(MC_DIR)/shard-%.json: $(BIN) $(MACHINE) $(MC_PERTURBATIONS) $(RUNS)/iteration1/controller_x.json $(RUNS)/iteration1/controller_y.json $(COMP_FILES)
	mkdir -p $(@D)
	$(BIN) robustness --plant $(MACHINE) --perturbations $(MC_PERTURBATIONS) --samples $(MC_SAMPLES) \
	  --seed $(MC_SEED) --controller $(RUNS)/iteration1/controller_x.json \
	  --controller $(RUNS)/iteration1/controller_y.json $(COMP) --shard $*/$(MC_SHARDS) -o $@
montecarlo: $(MC_SHARD_FILES)
	$(BIN) robustness --merge $^ --svg $(MC_DIR)/robust.svg -o $(MC_DIR)/robust.json

# Everything, then the iterations' closing summaries and verdicts (the report is written even
# when one fails).
all: $(RUNS)/report.html
	@echo && $(BIN) summary $(EVALS) --detail
	@echo "Figures: $(RUNS)/iteration*/plots/*.svg …; all iterations on one page: $(RUNS)/report.html (make report-check renders it)"
	@fail=0; for e in $(EVALS); do grep -q '"all_checks_passed": true' $$e || { echo "$$e: the controllers fail the checks listed above" >&2; fail=1; }; done; exit $$fail
