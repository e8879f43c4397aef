# The README's two commands: `make demo` and `make test` (`make test-fast`: without the slow
# tests). Each creates .venv when missing.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# This machine's disk holds these two CUDA wheels (the CPU 2.13 wheel lacks a torchvision);
# elsewhere: make TORCH_SPEC="torch torchvision" (or whatever your platform needs).
TORCH_SPEC ?= torch==2.14.1 torchvision==0.29.1
PYTEST_ARGS ?=
# Minutes `make demo` may take on this machine; it measures the machine and scales the
# training schedule to fit (0: the config's full schedule, unmeasured).
DEMO_BUDGET_MIN ?= 30

.PHONY: demo test test-fast lint layout install clean-demo weights

# WordNet 3.0 for the lexicon's open vocabulary (vlgrasp/language/wordnet_source.py): Debian's
# wordnet-base and wordnet-sense-index, copied with the package's lexnames table into the
# folder NLTK searches inside the venv.  WORDNET_DICT: another WordNet 3.0 dict folder (no apt).
WORDNET_DICT ?= /usr/share/wordnet
WORDNET := $(VENV)/share/nltk_data/corpora/wordnet

install: $(STAMP)

$(WORDNET)/lexnames: vlgrasp/language/data/wordnet-lexnames
	@mkdir -p $(VENV)
	@if [ ! -f $(WORDNET_DICT)/index.sense ]; then \
	  echo "installing WordNet 3.0 (Debian's wordnet-base, wordnet-sense-index) ..."; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    --no-install-recommends wordnet-base wordnet-sense-index) > $(VENV)/wordnet.log 2>&1 \
	  || (tail -n 20 $(VENV)/wordnet.log; echo "WARNING: WordNet did not install (run as" \
	      "root on Debian, or give WORDNET_DICT=<a WordNet 3.0 dict folder>); the lexicon" \
	      "runs without its open vocabulary"); fi
	@if [ -f $(WORDNET_DICT)/index.sense ]; then \
	  rm -rf $(WORDNET).tmp && mkdir -p $(WORDNET).tmp && cp $(WORDNET_DICT)/* $(WORDNET).tmp/ && \
	  (test -f $(WORDNET).tmp/lexnames || cp $< $(WORDNET).tmp/lexnames) && \
	  rm -rf $(WORDNET) && mv $(WORDNET).tmp $(WORDNET); fi

$(STAMP): pyproject.toml | $(WORDNET)/lexnames
	@test -x $(PY) || python3 -m venv $(VENV)
	@# The CUDA torch build this disk holds fills ~7 GB of the venv; say so before pip does.
	@free_gb=$$(df -Pk $(VENV) | awk 'NR == 2 {print int($$4 / 1048576)}'); \
	  if [ "$$free_gb" -lt 8 ]; then \
	    echo "warning: $$free_gb GB free under $(VENV); torch + torchvision need ~7 GB"; fi
	@echo "installing into $(VENV) (log: $(VENV)/install.log) ..."
	@$(PY) -m pip install $(TORCH_SPEC) > $(VENV)/install.log 2>&1 \
	  || (tail -n 30 $(VENV)/install.log; exit 1)
	@$(PY) -m pip install -e '.[dev]' >> $(VENV)/install.log 2>&1 \
	  || (tail -n 30 $(VENV)/install.log; exit 1)
	@touch $(STAMP)

demo: $(STAMP)
	$(PY) -m demo --budget-min $(DEMO_BUDGET_MIN)

# The shipped weights (vlgrasp/weights/shipped): train the config's full schedule into
# WEIGHTS_RUN at this commit (or reuse a finished run: make weights RUN=DIR COMMIT=SHA, the
# commit it was trained at), export the trained tensors with their record, re-score them.
WEIGHTS_RUN ?= runs/weights
RUN ?=
COMMIT ?=

weights: $(STAMP)
	@set -e; run="$(RUN)"; commit="$(COMMIT)"; \
	if [ -z "$$run" ]; then \
	  run="$(WEIGHTS_RUN)"; commit="$${commit:-$$(git rev-parse HEAD)}"; \
	  git diff --quiet HEAD -- || echo "warning: uncommitted changes; the record names $$commit"; \
	  echo "$(PY) -m demo --budget-min 0 --run $$run"; \
	  $(PY) -m demo --budget-min 0 --run "$$run"; \
	fi; \
	echo "$(PY) -m vlgrasp.weights --run $$run $${commit:+--commit $$commit}"; \
	$(PY) -m vlgrasp.weights --run "$$run" $${commit:+--commit "$$commit"}; \
	$(PY) -m vlgrasp.weights --check

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

test-fast: $(STAMP)
	$(PY) -m pytest -m "not slow" $(PYTEST_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check vlgrasp sim_grasp demo tests benchmarks docs train.py evaluate.py

# docs/design.md's Layout section, regenerated from the tree (tests/test_layout.py checks it).
layout:
	python3 docs/layout.py --write

clean-demo:
	rm -rf data/generated/demo runs/demo
