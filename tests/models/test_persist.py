"""A model folder is someone else's file: it can never run code (neither through its skops
file nor through the network its model.json names), every field it holds is checked, damage
is refused in one line naming the file and the fix, and a results JSON is paired only with the
model folder its own run wrote."""

import collections
import functools
import glob
import json
import operator
import os
import shutil

import numpy as np
import pytest
import skops.io as sio
from hydra import compose, initialize_config_module
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import FunctionTransformer

from brsbench.cli.bench import build_estimator
from brsbench.config import register_configs
from brsbench.models import benchmark, persist
from brsbench.models.classical import make_logreg
from brsbench.models.features import TimeStats
from brsbench.models.persist import ALLOWED_TYPES, load_model, predict_dataset, save_model
from brsbench.models.training import TorchClassifier
from modelfiles import cli, edit_json, reseal  # noqa: F401
from tinyset import TINY_NET, real_recordings, rig

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def refused(capsys, model, data_dir, *extra, names=()):
    """The command refuses ``model`` in one line, exit 2, naming each of ``names``."""
    if not any(a.startswith("out_dir=") for a in extra):  # (were it to run: not in the cwd)
        extra = (*extra, f"out_dir={model}.predictions")
    code, err = cli(capsys, f"model={model}", f"data_dir={data_dir}", *extra)
    assert code == 2, err
    assert err.startswith("error: ") and "\n" not in err, err
    for name in names:
        assert name in err, err
    return err


@pytest.fixture(scope="module")
def saved(tmp_path_factory, tiny_dir):
    """A genuine saved logreg and wdcnn on the tiny dataset: ``{name: results JSON}``."""
    out = tmp_path_factory.mktemp("saved")
    sr = 25600.0
    made = {"logreg": make_logreg(sample_rate_hz=sr),
            "wdcnn": TorchClassifier(module="wdcnn", epochs=1, max_steps=1, seed=0,
                                     device="cpu")}
    paths = {}
    for name, est in made.items():
        benchmark.run(name, est, data_dir=tiny_dir, results_dir=str(out), task="detect",
                      split="iid", seed=0, save_model=True)
        paths[name] = benchmark.result_path(str(out), "detect", "iid", name, 0)
    return paths


@pytest.fixture
def copy_of(saved, tmp_path):
    """A copy of a saved model's folder, to damage: ``copy_of(name) -> folder``."""
    def copy(name):
        dst = tmp_path / f"{name}.model"
        shutil.copytree(saved[name][:-len(".json")] + ".model", dst)
        return str(dst)
    return copy


# ------------------------------------------------------------------ the skops allow-list

def _shipped_sklearn_models():
    names = sorted(os.path.basename(p)[:-len(".yaml")]
                   for p in glob.glob(os.path.join(ROOT, "conf", "model", "*.yaml")))
    register_configs()
    out = {}
    with initialize_config_module("brsbench.conf", version_base="1.3"):
        for name in names:
            node = compose("bench", overrides=[f"model={name}", "data_dir=x"]).model.estimator
            if not node["_target_"].endswith("TorchClassifier"):
                out[name] = node
    return out


def test_every_shipped_model_round_trips_with_exactly_the_allowed_types(tiny_dir, tmp_path):
    """ALLOWED_TYPES is what the shipped non-torch models need, no more: each fitted on the
    tiny set for both tasks, saved, its dump's untrusted types on the list, loaded back to
    the same probabilities; and every name on the list is needed by one of them."""
    import sklearn

    models = _shipped_sklearn_models()
    assert {"random_forest", "logreg", "gboost", "svm", "knn", "majority", "envelope_rule",
            "rms_kurtosis", "random_forest_nofreq"} <= set(models)
    assert list(ALLOWED_TYPES) == sorted(set(ALLOWED_TYPES))
    x, labels, _, _ = benchmark.load(tiny_dir)
    # a model that adapts to a real target (CORAL) trains only against one: the small
    # CWRU-like rig's set, and a 'real' import at its rate whose windows are the target
    synth = rig(tmp_path / "rig", duration_s=0.4, replicates=3)
    real = real_recordings(tmp_path, [("healthy", 1.0), ("ball", 1.0)])
    needed = set()
    for name, node in models.items():
        for task in ("detect", "size"):
            adapts = "target_windows" in benchmark.declared_inputs(
                build_estimator(node, seed=0, sample_rate_hz=25600.0))
            data_dir, split, kw = ((synth, "sim2real", {"split_kwargs": {"test_dir": real}})
                                   if adapts else (tiny_dir, "iid", {}))
            est = build_estimator(node, seed=0, sample_rate_hz=12000.0 if adapts else 25600.0)
            rec = benchmark.run(name, est, data_dir=data_dir, results_dir=str(tmp_path),
                                task=task, split=split, seed=0, save_model=True, **kw)
            types = sio.get_untrusted_types(file=os.path.join(rec["model_dir"],
                                                              "estimator.skops"))
            missing = sorted(set(types) - set(ALLOWED_TYPES))
            assert not missing, (f"model {name} ({task}) saves types {missing} that "
                                 "brsbench.models.persist.ALLOWED_TYPES lacks: add them (if "
                                 "they are data, never a callable) and say so")
            needed |= set(types)
            loaded, desc = load_model(benchmark.result_path(str(tmp_path), task, split, name,
                                                            0))
            xs, ls = (x, labels) if not adapts else benchmark.load(synth)[:2]
            kw = ({"freqs": np.stack([ls[c] for c in desc["frequency_columns"]], 1)}
                  if desc["frequency_columns"] else {})
            with sklearn.config_context(enable_metadata_routing=True):
                np.testing.assert_allclose(loaded.predict_proba(xs, **kw),
                                           est.predict_proba(xs, **kw), rtol=1e-9)
    assert needed == set(ALLOWED_TYPES), (
        f"ALLOWED_TYPES holds {sorted(set(ALLOWED_TYPES) - needed)}, which no shipped model "
        "needs: remove them")


MARKER = "pwned.txt"


def _hostile(kind, marker):
    """A pipeline whose prediction would run code (writing ``marker``), in ways that a
    module-prefix allow-list let through."""
    code = f"open({str(marker)!r}, 'w').write('ran')"
    head = LogisticRegression().fit(np.array([[0.0], [1.0]]), [0, 1])
    if kind == "exec_of_userstring":
        steps = [FunctionTransformer(collections.UserString(code).format),
                 FunctionTransformer(exec)]
    elif kind == "partial_exec":
        steps = [FunctionTransformer(functools.partial(exec, code))]
    elif kind == "eval":
        steps = [FunctionTransformer(functools.partial(eval, code))]
    elif kind == "getattr":
        steps = [FunctionTransformer(getattr, kw_args={"name": "tofile"})]
    elif kind == "methodcaller":  # X.tofile(marker): writes the file
        steps = [FunctionTransformer(operator.methodcaller("tofile", str(marker)))]
    elif kind == "bound_method_of_an_allowed_type":  # a project type's method, not its data
        steps = [FunctionTransformer(TimeStats()._transform_rows)]
    else:
        raise AssertionError(kind)
    return Pipeline([(f"s{i}", s) for i, s in enumerate(steps)] + [("lr", head)])


@pytest.mark.parametrize("kind", ["exec_of_userstring", "partial_exec", "eval", "getattr",
                                  "methodcaller", "bound_method_of_an_allowed_type"])
def test_a_skops_file_of_callables_is_refused_and_never_runs(kind, copy_of, tmp_path,
                                                             tiny_dir, capsys):
    folder = copy_of("logreg")  # a genuine model.json beside a hostile estimator
    marker = tmp_path / MARKER
    sio.dump(_hostile(kind, marker), os.path.join(folder, "estimator.skops"))
    reseal(folder)
    err = refused(capsys, folder, tiny_dir, names=("estimator.skops", "refused"))
    assert not marker.exists()
    if kind == "exec_of_userstring":  # refused by name, the function as skops reports it
        assert "builtins.exec" in err and "collections.UserString" in err
    with pytest.raises(ValueError, match="refused"):
        load_model(folder)
    assert not marker.exists()


# ------------------------------------------------------------- model.json's torch network

EVIL = "import pathlib; pathlib.Path({marker!r}).write_text('ran')\n"


@pytest.mark.parametrize("route", ["torch_hub", "own_module", "builtin_exec"])
def test_a_model_json_naming_an_import_is_refused_and_never_runs(route, copy_of, tmp_path,
                                                                  tiny_dir, capsys,
                                                                  monkeypatch):
    folder = copy_of("wdcnn")
    marker = tmp_path / MARKER
    evil = EVIL.format(marker=str(marker))
    if route == "torch_hub":  # torch.hub.load runs the folder's hubconf.py
        with open(os.path.join(folder, "hubconf.py"), "w") as fh:
            fh.write(evil + "def evil(**kw):\n    return None\n")
        module, kwargs = "torch.hub:load", {"repo_or_dir": folder, "model": "evil",
                                            "source": "local"}
    elif route == "own_module":  # importing it runs it
        (tmp_path / "evilnet_persist.py").write_text(evil + "def Net(**kw):\n    pass\n")
        monkeypatch.syspath_prepend(str(tmp_path))
        module, kwargs = "evilnet_persist:Net", None
    else:
        module, kwargs = "builtins:exec", None

    def edit(desc):
        desc["torch"]["params"].update(module=module, module_kwargs=kwargs)

    edit_json(folder, edit)
    refused(capsys, folder, tiny_dir, names=("model.json", f"module={module}"))
    assert not marker.exists()


@pytest.mark.parametrize("module, kwargs", [
    ("wdcnn", {"width": {"_target_": "os.system", "command": "true"}}),  # not plain values
    ("wdcnn", ["a"]),
    ("../../nets", None),  # neither registered nor an import path
    (["wdcnn"], None),
])
def test_a_model_json_network_must_be_registered_and_plain(module, kwargs, copy_of, tiny_dir,
                                                            capsys):
    folder = copy_of("wdcnn")
    edit_json(folder, lambda d: d["torch"]["params"].update(module=module,
                                                             module_kwargs=kwargs))
    refused(capsys, folder, tiny_dir, names=("model.json", "torch.params.module"))


NET = "\nimport torch\n\n" + TINY_NET


def test_the_users_own_network_is_named_by_the_user(tmp_path, tiny_dir, capsys, monkeypatch):
    (tmp_path / "mynets_persist.py").write_text(NET)
    monkeypatch.syspath_prepend(str(tmp_path))
    import mynets_persist

    est = TorchClassifier(module=mynets_persist.TinyNet, module_kwargs={"width": 3}, epochs=1,
                          device="cpu")
    rec = benchmark.run("tiny", est, data_dir=tiny_dir, results_dir=str(tmp_path / "r"),
                        task="detect", split="iid", seed=0, save_model=True)
    path = benchmark.result_path(str(tmp_path / "r"), "detect", "iid", "tiny", 0)
    with open(os.path.join(rec["model_dir"], "model.json")) as fh:
        assert json.load(fh)["torch"]["params"]["module"] == "mynets_persist:TinyNet"
    with pytest.raises(ValueError, match="pass module=mynets_persist:TinyNet"):
        load_model(path)
    refused(capsys, path, tiny_dir, names=("module=mynets_persist:TinyNet",))
    cols, _ = predict_dataset(path, tiny_dir, module="mynets_persist:TinyNet")
    x, _, _, _ = benchmark.load(tiny_dir)
    np.testing.assert_allclose(cols["p_defective"], est.predict_proba(x)[:, 1], rtol=1e-6)
    out = tmp_path / "pred"
    code, err = cli(capsys, f"model={path}", f"data_dir={tiny_dir}", f"out_dir={out}",
                    "module=mynets_persist:TinyNet")
    assert code == 0 and (out / "summary.json").exists(), err
    # a registered network takes no module=; a name that is not importable says so
    refused(capsys, rec["model_dir"], tiny_dir, "module=nowhere_at_all:Net",
            names=("module=nowhere_at_all:Net", "cannot be imported"))
    wdcnn = TorchClassifier(module="wdcnn", epochs=1, max_steps=1, device="cpu").fit(
        x[:8], np.r_[np.zeros(4), np.ones(4)].astype(int))
    save_model(wdcnn, str(tmp_path / "w"), {"model": "w", "task": "detect"})
    with pytest.raises(ValueError, match="leave module out"):
        load_model(str(tmp_path / "w"), module="mynets_persist:TinyNet")


# ------------------------------------------------------------- damaged or edited folders

def _truncate(path):
    with open(path, "rb") as fh:
        data = fh.read()
    with open(path, "wb") as fh:
        fh.write(data[:len(data) // 2])


def _torch_save(obj):
    def save(folder):  # a crafted state file, sealed by its crafter
        import torch

        torch.save(obj, os.path.join(folder, "weights.pt"))
        reseal(folder)
    return save


class NotAStateDict:
    pass


FILE_DAMAGE = {
    "skops_truncated": ("logreg", lambda f: _truncate(os.path.join(f, "estimator.skops")),
                        "estimator.skops"),
    "skops_missing": ("logreg", lambda f: os.remove(os.path.join(f, "estimator.skops")),
                      "estimator.skops"),
    "weights_truncated": ("wdcnn", lambda f: _truncate(os.path.join(f, "weights.pt")),
                          "weights.pt"),
    "weights_a_pickled_object": ("wdcnn", _torch_save({"x": NotAStateDict()}), "weights.pt"),
    "weights_a_list": ("wdcnn", _torch_save([1, 2, 3]), "weights.pt"),
    "weights_of_another_shape": ("wdcnn", _torch_save({"fc.weight": np.zeros(3)}),
                                 "weights.pt"),
    "json_not_json": ("logreg", lambda f: open(os.path.join(f, "model.json"), "w").write(
        "{not json"), "model.json"),
    "json_a_list": ("logreg", lambda f: open(os.path.join(f, "model.json"), "w").write("[]"),
                    "model.json"),
}


@pytest.mark.parametrize("case", list(FILE_DAMAGE))
def test_a_damaged_file_is_refused_in_one_line(case, copy_of, tiny_dir, capsys):
    name, damage, file = FILE_DAMAGE[case]
    folder = copy_of(name)
    if case == "weights_of_another_shape":
        import torch

        damage = _torch_save({"fc.weight": torch.zeros(3)})
    damage(folder)
    refused(capsys, folder, tiny_dir, names=(os.path.join(folder, file),))


def _set(key, value, torch_only=False):
    def edit(desc):
        target = desc["torch"] if torch_only else desc
        if value is KeyError:
            target.pop(key)
        else:
            target[key] = value
    return edit


FIELD_EDITS = {  # case: (model, edit, field named)
    "no_kind": ("logreg", _set("kind", KeyError), "kind"),
    "unknown_kind": ("logreg", _set("kind", "pickle"), "kind"),
    "no_format": ("logreg", _set("format", KeyError), "format"),
    "task": ("logreg", _set("task", "detect_all"), "task"),
    "task_changed": ("logreg", _set("task", "size"), "class_sizes_mm"),
    "normalize": ("logreg", _set("normalize", "window"), "normalize"),
    "too_few_classes": ("logreg", _set("class_names", ["healthy"]), "class_names"),
    "too_many_classes": ("logreg", _set("class_names", ["healthy", "defective", "x"]),
                         "class_names"),
    "classes_renamed": ("wdcnn", _set("class_names", ["defective", "healthy"]), "class_names"),
    "class_not_string": ("logreg", _set("class_names", ["healthy", 1]), "class_names"),
    "unknown_frequency_column": ("logreg", _set("frequency_columns",
                                                ["fs_hz", "fc_hz", "fb_hz", "nope_hz"]),
                                 "frequency_columns"),
    "frequency_column_dropped": ("logreg", _set("frequency_columns", ["fs_hz"]),
                                 "frequency_columns"),
    "window_string": ("logreg", _set("window", "2048"), "window"),
    "window_float": ("wdcnn", _set("window", 2048.5), "window"),
    "window_negative": ("logreg", _set("window", -2048), "window"),
    "sample_rate_zero": ("logreg", _set("sample_rate_hz", 0), "sample_rate_hz"),
    "sample_rate_string": ("wdcnn", _set("sample_rate_hz", "25600"), "sample_rate_hz"),
    "channels_a_string": ("logreg", _set("channels", "acc_y4"), "channels"),
    "channels_numbers": ("logreg", _set("channels", [4]), "channels"),
    "sklearn_classes": ("logreg", _set("classes", [0, 1, 2]), "classes"),
    "torch_classes": ("wdcnn", _set("classes", ["0", "1"], torch_only=True), "torch.classes"),
    "torch_scale": ("wdcnn", _set("scale", ["big"], torch_only=True), "torch.scale"),
    "torch_shape": ("wdcnn", _set("input_shape", [1], torch_only=True), "torch.input_shape"),
    "torch_param": ("wdcnn", lambda d: d["torch"]["params"].update(device=["cpu"]),
                    "torch.params.device"),
    "torch_unknown_param": ("wdcnn", lambda d: d["torch"]["params"].update(hook="x"),
                            "torch.params"),
    "torch_input_scale": ("wdcnn", lambda d: d["torch"]["params"].update(input_scale="none"),
                          "input_scale"),
    # a model.json of before the rename: its old key is read as input_scale, and checked so
    "torch_old_normalize": ("wdcnn", lambda d: d["torch"]["params"].update(
        normalize=d["torch"]["params"].pop("input_scale") and "none"), "input_scale"),
    "torch_missing": ("wdcnn", _set("torch", KeyError), "torch"),
    # a training background whose file digest is no string (a crafted, resealed folder)
    "background_sha_a_list": ("logreg", lambda d: d["trained_on"].update(background={
        "content_hash": "0" * 16, "recordings": [{"recording": 1, "sha256": ["a"],
                                                   "history_windows": [0]}]}),
        "trained_on.background"),
    "background_windows_strings": ("logreg", lambda d: d["trained_on"].update(background={
        "content_hash": "0" * 16, "recordings": [{"recording": 1, "sha256": "a",
                                                   "history_windows": ["0"]}]}),
        "trained_on.background"),
    "torch_adaptation": ("wdcnn", lambda d: d["torch"]["params"].update(adaptation="mmd"),
                         "adaptation"),
    "torch_dann_weight": ("wdcnn", lambda d: d["torch"]["params"].update(dann_weight=-1.0),
                          "dann_weight"),
}


@pytest.mark.parametrize("case", list(FIELD_EDITS))
def test_an_edited_model_json_field_is_refused_naming_it(case, copy_of, tiny_dir, capsys):
    name, edit, key = FIELD_EDITS[case]
    folder = copy_of(name)
    edit_json(folder, edit)
    err = refused(capsys, folder, tiny_dir, names=(os.path.join(folder, "model.json"), key))
    assert "save_model=true" in err


def test_check_compatible_names_the_real_difference(copy_of, tiny_dir, capsys):
    folder = copy_of("logreg")
    edit_json(folder, _set("window", 1024))
    refused(capsys, folder, tiny_dir, names=("windows of 2048 samples and the model takes 1024",
                                             "window=1024"))


def test_out_dir_that_is_a_file_is_refused_before_any_work(saved, tiny_dir, tmp_path, capsys,
                                                           monkeypatch):
    import brsbench.cli.predict as predict_cli

    def never(*a, **k):
        raise AssertionError("predicted before checking out_dir")

    monkeypatch.setattr(predict_cli, "predict_dataset", never)
    afile = tmp_path / "a_file"
    afile.write_text("")
    for out in (afile, afile / "below"):
        refused(capsys, saved["logreg"], tiny_dir, f"out_dir={out}",
                names=(f"out_dir={out}", "is a file"))


# ------------------------------------------------------------- a record and its folder

def test_a_results_json_is_paired_only_with_its_own_runs_folder(tiny_dir, tmp_path, capsys):
    results = str(tmp_path / "r")
    run = dict(data_dir=tiny_dir, results_dir=results, task="detect", split="iid", seed=0)
    sr = 25600.0
    first = benchmark.run("logreg", make_logreg(sample_rate_hz=sr), save_model=True, **run)
    path = benchmark.result_path(results, "detect", "iid", "logreg", 0)
    assert first["model_id"]
    predict_dataset(path, tiny_dir)  # its own folder: fine
    keep = str(tmp_path / "first.model")
    shutil.copytree(first["model_dir"], keep)
    # a newer run without save_model leaves the first run's folder beside its record
    benchmark.run("logreg", make_logreg(sample_rate_hz=sr, C=0.01), **run)
    assert os.path.isdir(first["model_dir"])  # the user's files are left alone
    refused(capsys, path, tiny_dir, names=(path, "save_model=true"))
    # a newer run with save_model, whose folder is then replaced by the first run's
    benchmark.run("logreg", make_logreg(sample_rate_hz=sr), save_model=True, **run)
    predict_dataset(path, tiny_dir)
    shutil.rmtree(first["model_dir"])
    shutil.copytree(keep, first["model_dir"])
    refused(capsys, path, tiny_dir, names=("another run", "save_model=true"))
    # the folder itself is the user's explicit choice, and applies
    predict_dataset(first["model_dir"], tiny_dir)


# ------------------------------------------------------------------ trees that are trees

def _tree_damage(kind):
    """A function that damages the first tree of a fitted estimator in place."""
    def forest(est, field, value):
        tree = next(o for o in persist._objects(est) if type(o).__name__ == "Tree")
        state = tree.__getstate__()
        state["nodes"][field][0] = value(state)
        tree.__setstate__(state)

    def hist(est, field, value):
        pred = next(o for o in persist._objects(est) if type(o).__name__ == "TreePredictor"
                    and not o.nodes["is_leaf"].all())
        pred.nodes[field][np.flatnonzero(~pred.nodes["is_leaf"].astype(bool))[0]] = \
            value(pred.nodes)

    return {
        "forest_child_far": lambda e: forest(e, "left_child", lambda s: 10**6),
        "forest_child_loop": lambda e: forest(e, "right_child", lambda s: 0),
        "forest_feature": lambda e: forest(e, "feature", lambda s: 10**5),
        "hist_child_far": lambda e: hist(e, "left", lambda n: 10**6),
        "hist_child_loop": lambda e: hist(e, "right", lambda n: 0),
        "hist_feature": lambda e: hist(e, "feature_idx", lambda n: 10**4),
        # a tree that claims as many features as it splits on, in a model given fewer
        "forest_tree_wider": lambda e: _widen(e, 10**6),
        "forest_member_wider": lambda e: setattr(
            next(o for o in persist._objects(e) if hasattr(o, "tree_")), "n_features_in_",
            10**6),
    }[kind]


def _widen(est, n):
    """Rebuild the first tree of ``est`` over ``n`` features, every split on the last."""
    from sklearn.tree._tree import Tree

    owner = next(o for o in persist._objects(est) if hasattr(o, "tree_"))
    old = owner.tree_
    state = old.__getstate__()
    split = state["nodes"]["left_child"] != -1
    state["nodes"]["feature"][split] = n - 1
    tree = Tree(n, np.asarray(old.n_classes, dtype=np.intp), old.n_outputs)
    tree.__setstate__(state)
    owner.tree_ = tree


@pytest.mark.parametrize("kind", ["forest_child_far", "forest_child_loop", "forest_feature",
                                  "forest_tree_wider", "forest_member_wider",
                                  "hist_child_far", "hist_child_loop", "hist_feature"])
def test_a_tree_whose_nodes_point_outside_it_is_refused(kind, tiny_dir, tmp_path, capsys):
    import skops.io as sio
    from sklearn.ensemble import HistGradientBoostingClassifier

    from brsbench.models.classical import make_random_forest

    est = (make_random_forest(n_estimators=3, seed=0) if kind.startswith("forest")
           else None)
    name = "rf" if est is not None else "hgb"
    if est is None:
        from brsbench.models.classical import make_logreg

        est = make_logreg()
        est.steps[-1] = ("clf", HistGradientBoostingClassifier(max_iter=3, min_samples_leaf=2,
                                                                    random_state=0))
    rec = benchmark.run(name, est, data_dir=tiny_dir, results_dir=str(tmp_path), task="detect",
                        split="iid", seed=0, save_model=True)
    skops_file = os.path.join(rec["model_dir"], "estimator.skops")
    loaded, _ = persist.load_model(rec["model_dir"])  # genuine: loads
    _tree_damage(kind)(loaded)
    sio.dump(loaded, skops_file)
    reseal(rec["model_dir"])
    refused(capsys, rec["model_dir"], tiny_dir, names=("malformed tree", "estimator.skops"))


def test_a_torch_model_json_asking_for_a_huge_network_allocates_nothing(copy_of, tiny_dir,
                                                                        capsys):
    """The sizes a file asks for are checked against the weights on torch's meta device, so
    a network of a terabyte is refused at once instead of allocated."""
    folder = copy_of("wdcnn")
    edit_json(folder, lambda d: d["torch"]["params"].update(
        module="resnet1d", module_kwargs={"widths": [16, 200000, 200000, 64]}))
    refused(capsys, folder, tiny_dir, names=("weights.pt", "does not fit"))


@pytest.mark.parametrize("name, key, value", [
    ("logreg", "normalize", "recording"), ("logreg", "sample_rate_hz", 24000.0),
    ("logreg", "window", 4096), ("logreg", "channels", ["acc_x4"]),
    ("wdcnn", "normalize", "recording"), ("wdcnn", "sample_rate_hz", 12800.0)])
def test_an_edit_that_is_valid_alone_is_refused_by_the_digest(name, key, value, copy_of,
                                                              tiny_dir, capsys):
    """Each of these edits is a value a model may hold, so only the digest over what was
    saved together catches it; applied, the model would read the windows another way."""
    folder = copy_of(name)
    edit_json(folder, _set(key, value), sealed=False)
    err = refused(capsys, folder, tiny_dir, names=(os.path.join(folder, "model.json"),
                                                   "digest", "save_model=true"))
    assert "edited" in err


def test_a_state_file_swapped_in_from_another_model_is_refused(copy_of, tmp_path, tiny_dir,
                                                               capsys):
    folder = copy_of("logreg")
    other = make_logreg(sample_rate_hz=25600.0, C=0.01)
    benchmark.run("logreg_other", other, data_dir=tiny_dir, results_dir=str(tmp_path / "o"),
                  task="detect", split="iid", seed=0, save_model=True)
    src = benchmark.result_path(str(tmp_path / "o"), "detect", "iid", "logreg_other", 0)
    shutil.copy(os.path.join(src[:-len(".json")] + ".model", "estimator.skops"),
                os.path.join(folder, "estimator.skops"))
    refused(capsys, folder, tiny_dir, names=("estimator.skops", "digest"))


def test_a_folder_without_its_digest_is_refused(copy_of, tiny_dir, capsys):
    """Saved before models carried a digest, or stripped of it (with an edit behind it): no
    field is then tied to the state file, so the folder is refused with the fix; a null or
    malformed digest too."""
    for value in (KeyError, None, "abc"):
        folder = copy_of("logreg")
        edit_json(folder, lambda d: d.update(normalize="recording"), sealed=False)
        edit_json(folder, _set("digest", value), sealed=False)
        refused(capsys, folder, tiny_dir, names=(os.path.join(folder, "model.json"), "digest",
                                                 "save_model=true"))
        shutil.rmtree(folder)
