"""Save a CMA-ES run's start policy as ``start.zip`` in its run dir (recipe LSRFH256: the hand latch before any
generation), so that eval.compare can play it beside the run's ``final.zip`` (both read the run's config.yaml).

Run from the checkout: ``PYTHONPATH=. python agents/zoo/GripperTransport-v0/probes/save_start.py <run dir>``; the
model is built by train.train's own ``build_model`` from the run's config (``init_parameters`` and all), not
trained.
"""

import pathlib
import sys
import tempfile

import yaml

from train.train import build_model, save_model_with_stats

run_dir = pathlib.Path(sys.argv[1])
config = yaml.safe_load((run_dir / "config.yaml").read_text())
with tempfile.TemporaryDirectory() as tmp:
    model = build_model(config, pathlib.Path(tmp))
    save_model_with_stats(model, run_dir / "start.zip")
print(f"wrote {run_dir / 'start.zip'}: parameters {model.weights.tolist()}")
