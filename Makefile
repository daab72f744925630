# xytable: build, test, bench, and the thesis' pipeline (later targets add iterations).
CARGO ?= cargo
XYTABLE := target/release/xytable

.PHONY: build test bench lint fmt

build: $(XYTABLE)

$(XYTABLE): Cargo.toml Cargo.lock $(shell find src -name '*.rs')
	$(CARGO) build --release
	@touch $@

# What CI runs (.ci/run): build, formatting, lints, all tests.
test:
	$(CARGO) build --all-targets
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings
	$(CARGO) test

bench:
	$(CARGO) bench --bench kernels

fmt:
	$(CARGO) fmt --all
