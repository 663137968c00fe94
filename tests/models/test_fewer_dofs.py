"""The manifest's DOFs drive identification: ``auto`` inputs and channels (the 6-DOF lists of
today, unchanged), a plant of any DOF subset, errors naming the setting to change."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from synthetic import tiny_settings

from auvid.config import compose
from auvid.data.schema import (
    ETA,
    NU,
    auto_channels,
    auto_inputs,
    integrated_eta,
    read_dataset,
    write_dataset,
)
from auvid.denoise.settings import DenoiseSettings
from auvid.models.baselines import Persistence
from auvid.models.ensemble import EnsemblePlant
from auvid.models.features import Envelope, SampleError
from auvid.models.training import prepare
from auvid.settings import from_section

SIX = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]  # the lists before auto
FOUR = ["u", "v", "p", "r"]


def test_auto_resolves_to_the_six_dof_lists_and_to_what_a_ship_has():
    assert auto_channels(NU) == ["u", "v", "w"] and auto_inputs(NU) == SIX
    assert auto_channels(FOUR) == ["u", "v"]
    assert auto_inputs(FOUR) == ["u", "v", "p", "r", "phi", "delta1"]
    assert auto_inputs(["u", "v", "r"]) == ["u", "v", "r", "delta1"]
    # the propeller speed where the training tests vary it, last
    assert auto_inputs(["u", "v", "r"], ["n"]) == ["u", "v", "r", "delta1", "n"]
    assert integrated_eta(NU).all()
    assert [e for e, on in zip(ETA, integrated_eta(FOUR), strict=True) if on] == \
        ["x", "y", "phi", "psi"]
    assert [e for e, on in zip(ETA, integrated_eta(["u", "v", "r"]), strict=True) if on] == \
        ["x", "y", "psi"]
    # conf/ selects auto, which is today's list for the simulated AUV
    cfg = compose([])
    assert cfg.model.inputs == "auto" and cfg.denoise.channels == "auto"
    d = from_section(DenoiseSettings, cfg.denoise, "denoise")
    assert d.for_dataset(NU, "m").channels == ("u", "v", "w")
    with pytest.raises(ValueError, match="name the channels in denoise.channels"):
        d.for_dataset(["p", "r"], "data/x/manifest.json")


def _four_dof(study_dir, tiny_tables):
    """The tiny dataset with w and q (and their columns) absent, as an import of a ship gives."""
    manifest, tables = copy.deepcopy(tiny_tables)  # the session's fixture stays 6-DOF
    manifest.dofs = FOUR
    four = {n: f.drop(columns=["w", "q"]).assign(n=20.0 + f["u"]) for n, f in tables.items()}
    write_dataset(study_dir / "data/four", manifest, four)
    return study_dir / "data/four"


def test_auto_inputs_train_the_same_six_dof_samples_and_the_dofs_of_a_four_dof_set(
        tiny_study, tiny_tables):
    model, train = tiny_settings()
    explicit, _ = tiny_settings(["model.inputs=[" + ",".join(SIX) + "]"])
    auto = prepare(tiny_study / "data/denoised", model, train)
    listed = prepare(tiny_study / "data/denoised", explicit, train)
    assert auto.inputs == listed.inputs == SIX and auto.dofs == list(NU)
    np.testing.assert_array_equal(auto.x_fit, listed.x_fit)
    np.testing.assert_array_equal(auto.y_fit, listed.y_fit)

    four = prepare(_four_dof(tiny_study, tiny_tables), model, train)
    # its propeller speed varies (20 + u rps): an input, like a rudder
    assert four.dofs == FOUR and four.inputs == ["u", "v", "p", "r", "phi", "delta1", "n"]
    assert four.x_fit.shape[-1] == 7 and four.envelope.names == four.inputs
    # a propeller held at one speed tells the models nothing: not an input
    manifest, tables = copy.deepcopy(tiny_tables)
    manifest.dofs = FOUR
    write_dataset(tiny_study / "data/steady", manifest,
                  {n: f.drop(columns=["w", "q"]).assign(n=11.0) for n, f in tables.items()})
    steady = prepare(tiny_study / "data/steady", model, train)
    assert steady.inputs == ["u", "v", "p", "r", "phi", "delta1"]
    # a hand-written 6-DOF list on 4-DOF data names the setting, not KeyError: 'w'
    with pytest.raises(SampleError, match=r"no column\(s\) \['w', 'q'\] of model.inputs .* set "
                                          "model.inputs"):
        prepare(tiny_study / "data/four", explicit, train)


def test_denoise_channels_auto_reads_the_manifest_and_a_missing_channel_names_the_setting(
        tiny_study, tiny_tables):
    from auvid.denoise.dataset import load_inputs

    cfg = compose([])
    auto = from_section(DenoiseSettings, cfg.denoise, "denoise")
    listed = from_section(DenoiseSettings, compose(["denoise.channels=[u,v,w]"]).denoise, "denoise")
    six = tiny_study / "data/denoised"
    a, b = load_inputs(six, tiny_study / "none", auto, log=lambda *_: None), \
        load_inputs(six, tiny_study / "none", listed, log=lambda *_: None)
    assert a.channels == b.channels == ["u", "v", "w"]
    for name in a.noisy:
        np.testing.assert_array_equal(a.noisy[name], b.noisy[name])
    four = _four_dof(tiny_study, tiny_tables)
    assert load_inputs(four, tiny_study / "none", auto, log=lambda *_: None).channels == ["u", "v"]
    with pytest.raises(ValueError, match=r"no column\(s\) \['w'\] to denoise: set denoise.channels"):
        load_inputs(four, tiny_study / "none", listed, log=lambda *_: None)


def test_a_four_dof_plant_integrates_x_y_psi_phi_only_and_holds_the_rest():
    inputs = ["u", "v", "p", "r", "phi", "delta1"]
    lo = np.array([-3.0, -3, -3, -3, -1, -0.5])
    plant = EnsemblePlant(Persistence(FOUR), inputs, 3, 0.1,
                          Envelope.fit(np.stack([lo, -lo])[:, None], inputs, 0.1), FOUR)
    state = np.zeros(12)
    state[[0, 1, 3, 5]] = [1.0, 0.1, 0.01, 0.05]  # u v p r
    state[8], state[9], state[10] = 10.0, 0.02, 0.0  # z (a filled depth), phi, theta
    plant.reset(state, np.zeros(2))
    for _ in range(20):
        out = plant.step(np.zeros(2))
    np.testing.assert_allclose(out[[0, 1, 3, 5]], state[[0, 1, 3, 5]])  # persistence
    assert out[2] == 0.0 and out[4] == 0.0  # w, q: not modelled, never invented
    assert out[8] == 10.0 and out[10] == 0.0  # z, theta: not integrated
    assert out[9] == pytest.approx(0.02 + 20 * 0.1 * 0.01, rel=1e-3)  # phi from p
    assert out[11] == pytest.approx(20 * 0.1 * 0.05, rel=1e-3)  # psi from r
    assert out[6] > 1.9 and out[7] > 0.0  # x, y: the turning track
    with pytest.raises(ValueError, match="non-empty subset"):
        EnsemblePlant(Persistence(["u", "speed"]), inputs, 3, 0.1, plant.envelope, ["u", "speed"])


def test_the_four_dof_dataset_reads_back_with_its_dofs(tiny_study, tiny_tables):
    manifest, tables = read_dataset(_four_dof(tiny_study, tiny_tables))
    assert manifest.dofs == FOUR and not {"w", "q"} & set(next(iter(tables.values())).columns)


def test_tune_studies_only_the_dofs_the_data_have(tiny_study, tiny_tables):
    from auvid.config import ConfigError
    from auvid.tuning.matrix import tune_job
    from auvid.tuning.study import key_parts

    _four_dof(tiny_study, tiny_tables)
    HOLD = "tune.objective.holdout=[turn_15]"  # a training test of the tiny dataset
    def tune_settings(cfg):
        job = tune_job(cfg)
        return job.tune, job.model, job.train

    t, model, _ = tune_settings(compose(["paths.denoised=data/four", HOLD]))
    # the inputs the train stage resolves: the varying propeller speed too
    assert t.dofs == ("u", "v", "p", "r") and \
        model.inputs == ("u", "v", "p", "r", "phi", "delta1", "n")
    # the 6-DOF data: every DOF, and the studies' key of the listed inputs (the same studies)
    t6, auto, train = tune_settings(compose([HOLD]))
    _, listed, _ = tune_settings(compose([HOLD, "model.inputs=[" + ",".join(SIX) + "]"]))
    assert t6.dofs == tuple(NU) and auto.inputs == tuple(SIX)
    assert key_parts(t6, auto, train, "h") == key_parts(t6, listed, train, "h")
    with pytest.raises(ConfigError, match="tune.only_dof='w': .*data/four/manifest.json has DOFs"):
        tune_settings(compose(["paths.denoised=data/four", HOLD, "tune.only_dof=w"]))
    from auvid.tuning.matrix import dtcn_objective

    t9, model9, train9 = tune_settings(compose(["paths.denoised=data/four", "tune.objective.holdout=[zz_9]"]))
    with pytest.raises(ConfigError, match=r"tune.objective.holdout: \['zz_9'\] are not training "
                                          "tests of .*data/four/manifest.json"):
        dtcn_objective(t9, model9, train9, tiny_study / "data/four")


def test_state_figures_show_the_dofs_modelled_and_the_angles_they_drive(tmp_path, monkeypatch):
    from auvid.evaluation.figures import panels

    assert panels(NU) == ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi"]  # as before
    assert panels(FOUR) == ["u", "v", "p", "r", "phi", "psi"]
    assert panels(["u", "v", "r"]) == ["u", "v", "r", "psi"]
    import pandas as pd

    from auvid.data.schema import COLUMNS
    from auvid.evaluation import figures as fg
    from auvid.evaluation.accuracy import Prediction

    n, drawn, save = 50, {}, fg.save_figure

    def keep(fig, path):
        drawn[path.name] = [ax.get_ylabel() for ax in fig.axes if ax.get_visible()]
        return save(fig, path)

    monkeypatch.setattr(fg, "save_figure", keep)
    frame = pd.DataFrame({c: np.linspace(0, 1, n) for c in COLUMNS})
    for name, dofs in (("six", NU), ("four", FOUR)):
        data = frame.drop(columns=["w", "q"]) if name == "four" else frame
        pred = {"dtcn": {name: Prediction("dtcn", name, 0, free=np.zeros((n, 12)))}}
        assert fg.state_panels(data, pred, name, tmp_path, dofs).is_file()
    assert [y.split(" ")[0] for y in drawn["states_six.png"]] == panels(NU)
    assert [y.split(" ")[0] for y in drawn["states_four.png"]] == panels(FOUR)


@pytest.mark.parametrize("vehicle, family", [("remus100", "fossen6dof"), ("kvlcc2", "maneuvering")])
def test_the_mechanistic_baseline_follows_the_vessel_family_on_four_dofs(tiny_study, tiny_tables,
                                                                         vehicle, family):
    from auvid.models.ensemble import load_ensemble, load_predictor
    from auvid.models.identify import identify
    from auvid.models.maneuvering import ManeuveringModel
    from auvid.stages.train import _physics

    folder = _four_dof(tiny_study, tiny_tables)
    model, train = tiny_settings(["train.baselines=[mechanistic]", "train.epochs=1"])
    out = identify(folder, model, train, None, tiny_study / "models", "h",
                   _physics(compose([f"vehicle={vehicle}"])))
    (tiny_study / "models").mkdir(exist_ok=True)
    assert out.methods["mechanistic"]["family"] == family
    pred, meta = load_predictor(tiny_study / "models", "mechanistic")
    assert isinstance(pred, ManeuveringModel) == (family == "maneuvering")
    assert meta["dofs"] == FOUR and pred.dofs == FOUR
    plant = load_ensemble(tiny_study / "models", "mechanistic")
    _, tables = read_dataset(folder, split="validation")
    frame = next(iter(tables.values()))
    start = np.stack([frame[c].to_numpy(float) if c in frame else np.zeros(len(frame))
                      for c in ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi")],
                     axis=1)[meta["window"] - 1]
    assert plant.actuators == ("delta1", "delta2", "n")  # the logs vary the propeller speed
    with pytest.raises(ValueError, match=r"give reset the \['n'\] too"):
        plant.reset(start, np.array([frame["delta1"].iloc[0], 0.0]))
    # path following commands the rudders alone: the propeller speed is held
    with pytest.raises(ValueError, match=r"hold takes \['n'\]"):
        plant.hold(rpm=20.0)
    plant.hold(n=float(frame["n"].iloc[0]))
    plant.reset(start, np.array([frame["delta1"].iloc[0], 0.0]))
    held = plant.features(start[None], plant._held)[0, plant.inputs.index("n")]
    assert held == frame["n"].iloc[0]
    plant.reset(start, np.array([frame["delta1"].iloc[0], 0.0, frame["n"].iloc[0]]))
    for _ in range(10):  # rudders only: the plant keeps the propeller speed it was given
        state = plant.step(np.array([frame["delta1"].iloc[0], 0.0]))
    assert plant._held[0, 2] == frame["n"].iloc[0]
    assert np.isfinite(state).all() and state[2] == 0.0 and state[4] == 0.0
    assert abs(state[0] - start[0]) < 0.2  # surge stays near the approach speed


def test_train_on_a_ship_asks_no_tuned_values_for_the_dofs_it_lacks(tiny_study, tiny_tables,
                                                                     monkeypatch):
    """The tuning of a 4-DOF dataset covers its DOFs: the train stage names no missing w or q
    (the DOFs it does not have), and a missing DOF it does have is still reported."""
    import json
    import warnings

    import pandas as pd
    from synthetic import tiny_cfg

    from auvid.stages import train

    _four_dof(tiny_study, tiny_tables)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tiny_study / 'mlflow.db'}")
    hp = {"lr": 2e-3, "weight_decay": 2e-4, "neurons": 5, "keys": 2, "value": 0.8, "sampler": "dbo"}
    tuned = tiny_study / "data/tuned/hyperparameters.json"
    tuned.parent.mkdir(parents=True, exist_ok=True)
    cfg = tiny_cfg(["paths.denoised=data/four", "train.seeds=[0]", "train.epochs=1",
                    "train.baselines=[persistence]", "train.mirror=[]"])
    for dofs, missing in ((FOUR, None), (["u", "v", "r"], "seed 0 DOF p")):
        tuned.write_text(json.dumps({"0": {d: hp for d in dofs}}))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            train.run(cfg)
        told = [str(w.message) for w in caught if "no tuned hyperparameters" in str(w.message)]
        if missing is None:
            assert told == []
        else:
            assert len(told) == 1 and f"for {missing};" in told[0]
            assert " w" not in told[0].split(";")[0] and " q" not in told[0].split(";")[0]
        summary = pd.read_csv("reports/tables/train_summary.csv")
        dbo = summary[summary.method == "dbo-dtcn"]
        assert sorted(dbo.dof) == sorted(FOUR)
        assert sorted(dbo[dbo.tuned].dof) == sorted(dofs)
