"""The model registry on a real scratch SQLite MLflow store: a DTCN is registered as weights plus
auvid's loader, loads back in a fresh process with the same outputs, holds no pickle that runs
code, and a version in another format (an ``mlflow.pytorch`` pickle) is refused."""

from __future__ import annotations

import json
import os
import pickletools
import subprocess
import sys
import zipfile
from types import SimpleNamespace

import mlflow
import numpy as np
import pytest
import torch

from auvid import tracking
from auvid.config import compose
from auvid.models.dtcn import DTCN, DTCNConfig
from auvid.models.features import Envelope, Scaler
from auvid.models.training import FitResult, ModelSpec
from auvid.tracking import registry

INPUTS = ["u", "v", "r", "delta_r"]
WINDOW = 10
# what torch.save of a float32 state dict names: rebuilt by torch's weights_only unpickler
SAFE_GLOBALS = {"collections OrderedDict", "torch._utils _rebuild_tensor_v2", "torch FloatStorage"}


def _trained(seed: int = 0):
    """A random small DTCN as a ``FitResult`` and the data it would be trained on."""
    torch.manual_seed(seed)
    model = DTCN(DTCNConfig(len(INPUTS), WINDOW, filters=8, neurons=4, keys=2)).eval()
    spec = ModelSpec("u", {"lr": 1e-3, "weight_decay": 0.0, "neurons": 4, "keys": 2}, seed)
    result = FitResult(spec=spec, model=model, val_rmse=0.1, epochs=1, best_epoch=0,
                       history=[0.1], wall_s=0.0, windows_per_s=1.0)
    x = np.random.default_rng(seed).normal(size=(8, WINDOW, len(INPUTS))).astype(np.float32)
    y = np.random.default_rng(seed + 1).normal(size=(8, 1))
    data = SimpleNamespace(inputs=INPUTS, window=WINDOW, target="increment", dt=0.04, x_es=x,
                           scaler=Scaler.fit(x, y), envelope=Envelope.fit(x, INPUTS, 0.25))
    return result, data


def _register(cfg, name: str, seed: int = 0):
    result, data = _trained(seed)
    with tracking.stage_run(cfg, "demo"):
        logged = registry.log_dtcn(result, data, "dtcn", "hash", name=f"dtcn-s{seed}-u",
                                   registered_model_name=name, tags={"method": "dtcn",
                                                                     "seed": seed})
    return result, logged


def test_a_registered_dtcn_loads_in_a_fresh_process_with_the_same_outputs(study_dir, tracked,
                                                                         capfd):
    cfg = compose(tracked)
    name = f"{cfg.study_name}-dtcn-u"
    result, logged = _register(cfg, name)
    out = capfd.readouterr()
    assert "ickle" not in out.out + out.err  # no pickle warning from MLflow
    version = logged.registered_model_version
    mv = mlflow.MlflowClient().get_model_version(name, version)
    assert mv.source == logged.artifact_uri and mv.run_id == logged.run_id
    assert (mv.tags["method"], mv.tags["seed"]) == ("dtcn", "0")
    tracking.set_model_alias(name, "champion", version)

    x = np.random.default_rng(42).normal(size=(3, WINDOW, len(INPUTS))).astype(np.float32)
    np.save(study_dir / "x.npy", x)
    with torch.no_grad():
        expected = result.model(torch.as_tensor(x)).numpy()
    code = (
        "import sys, json, numpy as np, torch\n"
        "from auvid.tracking import load_registered_dtcn\n"
        "torch.set_num_threads(int(sys.argv[4]))  # the parent's: the same reduction order\n"
        "x = torch.as_tensor(np.load('x.npy'))\n"
        "loads = [((sys.argv[1],), {}), ((sys.argv[2],), {'version': sys.argv[3]})]\n"
        "for i, (args, kw) in enumerate(loads):\n"
        "    m, info = load_registered_dtcn(*args, with_info=True, **kw)\n"
        "    assert not m.training and type(m).__name__ == 'DTCN'\n"
        "    with torch.no_grad():\n"
        "        np.save(f'y{i}.npy', m(x).numpy())\n"
        "    json.dump(info, open(f'info{i}.json', 'w'))\n"
        "sys.exit('mlflow.pytorch' in sys.modules)\n")
    # a fresh process on the same store ($MLFLOW_TRACKING_URI of the fixture)
    done = subprocess.run([sys.executable, "-c", code, f"models:/{name}@champion", name, version,
                           str(torch.get_num_threads())],
                          cwd=study_dir, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    for i in (0, 1):
        assert np.array_equal(np.load(study_dir / f"y{i}.npy"), expected)
        info = json.loads((study_dir / f"info{i}.json").read_text())
        assert info["format"] == registry.FORMAT and info["inputs"] == INPUTS
        assert info["window"] == WINDOW and info["dt"] == 0.04 and info["input"]["shape"] == [
            -1, WINDOW, len(INPUTS)]
        assert Scaler.from_dict(info["scaler"]).x_mean.shape == (len(INPUTS),)
        assert info["envelope"]["names"] == INPUTS


def test_the_registered_artifacts_hold_no_pickle_that_runs_code(study_dir, tracked):
    cfg = compose(tracked)
    name = f"{cfg.study_name}-dtcn-u"
    result, logged = _register(cfg, name)
    folder = mlflow.artifacts.download_artifacts(f"models:/{name}/{logged.registered_model_version}",
                                                 dst_path=str(study_dir / "dl"))
    files = sorted(p.name for p in os.scandir(folder))
    assert files == ["model.json", "weights.pt"]  # no MLmodel, python_model.pkl, data/model.pth
    weights = os.path.join(folder, "weights.pt")
    state = torch.load(weights, map_location="cpu", weights_only=True)
    assert all(isinstance(t, torch.Tensor) for t in state.values())
    assert all(torch.equal(t, result.model.state_dict()[k]) for k, t in state.items())
    with zipfile.ZipFile(weights) as z:
        pkl = z.read(next(n for n in z.namelist() if n.endswith("/data.pkl")))
    names = {arg for op, arg, _ in pickletools.genops(pkl) if "GLOBAL" in op.name}
    assert names <= SAFE_GLOBALS, names


def test_a_version_in_another_format_is_refused_before_anything_is_unpickled(study_dir, tracked):
    cfg = compose(tracked)
    name = f"{cfg.study_name}-old"
    result, _ = _trained()
    with tracking.stage_run(cfg, "demo"):
        # what the train stage registered before: mlflow.pytorch's pickle of the module
        old = mlflow.pytorch.log_model(result.model, name="old", serialization_format="pickle",
                                       pip_requirements=registry.TORCH_PIP_REQUIREMENTS,
                                       registered_model_name=name)
        lin = tracking.log_torch_model(torch.nn.Linear(3, 1), name="lin",
                                       registered_model_name=name)  # weights, but no DTCN
    for version, found in ((old.registered_model_version, "MLmodel"),
                           (lin.registered_model_version, "weights.pt")):
        with pytest.raises(registry.UnsupportedModelFormat,
                           match=r"not an auvid DTCN in format auvid-dtcn-weights/1") as exc:
            tracking.load_registered_dtcn(name, version=version)
        message = str(exc.value)
        assert "\n" not in message and "refusing to load it" in message and found in message


def test_model_uri_takes_a_uri_or_a_name_with_alias_or_version():
    assert registry.model_uri("m", alias="champion") == "models:/m@champion"
    assert registry.model_uri("m", version=3) == "models:/m/3"
    assert registry.model_uri("runs:/abc/dtcn-s0-u") == "runs:/abc/dtcn-s0-u"
    with pytest.raises(ValueError, match="either alias or version"):
        registry.model_uri("m")
    with pytest.raises(ValueError, match="not a URI"):
        registry.model_uri("models:/m@champion", version=1)
