"""The stereo model against the official implementation's reference data, checkpoints and the predict command."""

import json
import pickle

import numpy as np
import pytest
import torch
from conftest import REF, load_reference_module, run_cli

from clearstereo.model.checkpoint import CheckpointError, infer_config, load_depth_anything, load_weights, read_state_dict, save_model  # noqa: E402
from clearstereo.model.config import ModelConfig, RunOptions  # noqa: E402
from clearstereo.model.stereo import StereoModel  # noqa: E402

CONFIGS = {"vitl": "vitl", "vits": "vits", "raftstereo": None}
OUTPUTS = {"vitl": "outputs_A_vitl.npz", "vits": "outputs_A.npz", "raftstereo": "outputs_raftstereo_A.npz"}


def reference_state_dict(name: str) -> dict:
    rule = load_reference_module("init_rule")
    deterministic_state_dict, load_spec = rule.deterministic_state_dict, rule.load_spec

    keys = json.loads((REF / f"keys_{name}.json").read_text())
    spec = load_spec(REF / f"init_spec_{name}.json")
    fixed = dict(np.load(REF / "fixed_tensors.npz"))
    return deterministic_state_dict(keys, spec["norm_weight_keys"], {k: fixed[k] for k in spec["fixed_keys"]}, spec["alias_groups"])


def reference_model(name: str, **options) -> StereoModel:
    """The official architecture with the reference weights; `options` are run options (RunOptions)."""
    model = StereoModel(ModelConfig(mono_encoder=CONFIGS[name]), RunOptions(**options))
    model.load_state_dict(reference_state_dict(name), strict=True)
    return model.eval()


def inputs_a():
    d = np.load(REF / "inputs_A.npz")
    return [torch.from_numpy(d[k]).permute(2, 0, 1)[None].float() for k in ("left", "right")]


def assert_close(name, got, ref):
    got, ref = np.asarray(got, np.float64), np.asarray(ref, np.float64)
    assert got.shape == ref.shape, f"{name}: shape {got.shape} vs {ref.shape}"
    atol = 1e-4 * max(1.0, float(np.abs(ref).max()))
    err = np.abs(got - ref) - (atol + 1e-4 * np.abs(ref))
    assert (err <= 0).all(), f"{name}: max excess {err.max():.3e}"


@pytest.mark.parametrize("name", ["vitl", "vits", "raftstereo"])
def test_state_dict_keys_and_shapes_equal_official(name):
    keys = json.loads((REF / f"keys_{name}.json").read_text())
    with torch.device("meta"):  # no memory for 347M parameters
        model = StereoModel(ModelConfig(mono_encoder=CONFIGS[name]))
    assert [[k, list(v.shape), str(v.dtype).replace("torch.", "")] for k, v in model.state_dict().items()] == keys
    counts = json.loads((REF / f"param_counts_{name}.json").read_text())
    total = sum(p.numel() for p in model.parameters())
    assert total == counts["total_parameters"]


@pytest.mark.parametrize("name", ["vitl", "vits"])
def test_fused_model_equals_reference_outputs(name):
    torch.manual_seed(0)
    model = reference_model(name)
    left, right = inputs_a()
    ref = np.load(REF / OUTPUTS[name])
    trace = {}
    with torch.no_grad():
        low, final = model(left, right, iters=8, test_mode=True, trace=trace)
        vis = torch.stack(model(left, right, iters=8))
    got = {k: v.numpy() for k, v in trace.items()}
    got.update(disp_final=final.numpy(), disp_lowres_before_gf=low.numpy(), vis_disp_predictions=vis.numpy())
    for key in ref.files:
        assert key in got, f"{key} not produced"
        assert_close(key, got[key], ref[key])
    # eval-mode guidance is the Beta mean
    a, b = trace["ilf_beta_alpha"], trace["ilf_beta_beta"]
    assert torch.allclose(trace["ilf_guidance_G"], a / (a + b))


def test_vitl_32_iterations_equal_reference():
    model = reference_model("vitl")
    left, right = inputs_a()
    ref = np.load(REF / "outputs_A_vitl_iters32.npz")
    trace = {}
    with torch.no_grad():
        low, final = model(left, right, iters=32, test_mode=True, trace=trace)
    got = {"disp_final": final, "disp_lowres_before_gf": low, **trace}
    for key in ref.files:
        assert_close(key, got[key].numpy(), ref[key])


def test_raftstereo_baseline_equals_reference():
    model = reference_model("raftstereo")
    left, right = inputs_a()
    ref = np.load(REF / OUTPUTS["raftstereo"])
    with torch.no_grad():
        low, up = model(left, right, iters=8, test_mode=True)
        per_iter = torch.stack(model(left, right, iters=8))
    assert_close("flow_lowres", low.numpy(), ref["flow_lowres"])
    assert_close("flow_up", up.numpy(), ref["flow_up"])
    assert_close("flow_up_per_iter", per_iter.numpy(), ref["flow_up_per_iter"])


def test_alt_correlation_gives_the_same_result():
    left, right = inputs_a()
    outs = []
    for corr in ("reg", "alt"):
        model = reference_model("vits", corr_implementation=corr)
        with torch.no_grad():
            outs.append(model(left, right, iters=4, test_mode=True)[1])
    assert torch.allclose(outs[0], outs[1], atol=1e-4, rtol=1e-4)


def test_official_checkpoint_round_trips_through_predict(tmp_path):
    from PIL import Image

    from clearstereo.fileio import read_pfm

    model = reference_model("vits")
    ckpt = tmp_path / "official.pth"
    torch.save({f"module.{k}": v for k, v in model.state_dict().items()}, ckpt)  # as DataParallel saves
    d = np.load(REF / "inputs_A.npz")
    left, right = d["left"][:120, :150], d["right"][:120, :150]  # not a multiple of 32: pads and unpads
    Image.fromarray(left).save(tmp_path / "l.png")
    Image.fromarray(right).save(tmp_path / "r.png")
    res = run_cli(
        "predict",
        "--checkpoint",
        ckpt,
        "--left",
        tmp_path / "l.png",
        "--right",
        tmp_path / "r.png",
        "--iters",
        4,
        "--out",
        tmp_path / "d.pfm",
        "--png",
        tmp_path / "d.png",
        "--device",
        "cpu",
    )
    assert res.returncode == 0, res.stderr
    disp = read_pfm(tmp_path / "d.pfm")
    assert disp.shape == (120, 150)
    from clearstereo.model.inference import predict_disparity

    direct = predict_disparity(model, left.astype(np.float64), right.astype(np.float64), 4, torch.device("cpu"))
    assert np.allclose(disp, direct, atol=1e-3)
    assert (tmp_path / "d.png").stat().st_size > 0
    # Our own format carries the config and also loads in the official way (module. keys).
    ours = tmp_path / "ours.pth"
    save_model(model, ours)
    sd, cfg = read_state_dict(ours)
    assert cfg["architecture"]["mono_encoder"] == "vits" and set(sd) == set(model.state_dict())
    assert cfg["iterations"] == {"train": 22, "valid": 32} and "iters" not in cfg["architecture"]
    raw = torch.load(ours, weights_only=True)
    assert all(k.startswith("module.") for k in raw if k != "clearstereo.model_config")


class _Evil:
    def __reduce__(self):
        import os

        return (os.system, ("echo pwned > /tmp/clearstereo_pwned",))


def test_tampered_checkpoint_is_refused(tmp_path):
    bad = tmp_path / "evil.pth"
    with open(bad, "wb") as f:
        pickle.dump({"module.fnet.conv1.weight": _Evil()}, f)
    with pytest.raises(CheckpointError, match="refused"):
        read_state_dict(bad)
    from PIL import Image

    Image.new("RGB", (64, 32)).save(tmp_path / "a.png")
    Image.new("RGB", (64, 32)).save(tmp_path / "a2.png")  # a right view that is another file
    res = run_cli("predict", "--checkpoint", bad, "--left", tmp_path / "a.png", "--right", tmp_path / "a2.png", "--out", tmp_path / "x.pfm")
    assert res.returncode == 2 and "refused" in res.stderr and "Traceback" not in res.stderr
    import os

    assert not os.path.exists("/tmp/clearstereo_pwned")


def test_predict_user_errors(tmp_path):
    from PIL import Image

    Image.new("RGB", (64, 32)).save(tmp_path / "a.png")
    Image.new("RGB", (64, 32)).save(tmp_path / "a2.png")
    Image.new("RGB", (60, 32)).save(tmp_path / "b.png")
    model = reference_model("raftstereo")
    torch.save(model.state_dict(), tmp_path / "raft.pth")
    torch.save({"pretrained.cls_token": torch.zeros(1, 1, 384)}, tmp_path / "da.pth")
    cases = [
        (["--left", tmp_path / "missing.png", "--right", tmp_path / "a.png", "--checkpoint", tmp_path / "raft.pth"], "no such file"),
        (["--left", tmp_path / "a.png", "--right", tmp_path / "b.png", "--checkpoint", tmp_path / "raft.pth"], "a pair must have one size"),
        (["--left", tmp_path / "a.png", "--right", tmp_path / "a2.png", "--checkpoint", tmp_path / "da.pth"], "not a RAFT-Stereo"),
        (
            [
                "--left",
                tmp_path / "a.png",
                "--right",
                tmp_path / "a2.png",
                "--checkpoint",
                tmp_path / "raft.pth",
                "--mono-weights",
                tmp_path / "da.pth",
            ],
            "no monocular encoder",
        ),
    ]
    for args, message in cases:
        res = run_cli("predict", *args, "--out", tmp_path / "o.pfm")
        assert res.returncode == 2, res.stderr
        assert message in res.stderr and "Traceback" not in res.stderr


def test_strict_loading_reports_missing_unexpected_and_misshaped_keys():
    model = StereoModel(ModelConfig(mono_encoder=None))
    sd = dict(model.state_dict())
    sd.pop("fnet.conv2.bias")
    sd["fnet.extra.weight"] = torch.zeros(1)
    sd["update_block.mask.2.bias"] = torch.zeros(3)
    with pytest.raises(CheckpointError) as e:
        load_weights(StereoModel(ModelConfig(mono_encoder=None)), sd, "ckpt.pth")
    msg = str(e.value)
    assert (
        "1 missing: fnet.conv2.bias" in msg
        and "1 unexpected: fnet.extra.weight" in msg
        and "update_block.mask.2.bias: checkpoint (3,)" in msg
    )
    problems = load_weights(StereoModel(ModelConfig(mono_encoder=None)), sd, "ckpt.pth", strict=False)
    assert len(problems) == 3


def test_depth_anything_file_and_lbp_kernel(tmp_path):
    model = StereoModel(ModelConfig(mono_encoder="vits"))
    src = reference_model("vits")
    da = {k[len("cnet.depth_anything.") :]: v for k, v in src.state_dict().items() if k.startswith("cnet.depth_anything.")}
    torch.save(da, tmp_path / "depth_anything_v2_vits.pth")
    load_depth_anything(model, tmp_path / "depth_anything_v2_vits.pth")
    for k, v in model.cnet.depth_anything.state_dict().items():
        assert torch.equal(v, da[k])
    # a stored LBP kernel is ignored: the constant is rebuilt from the offsets
    sd = dict(src.state_dict())
    sd["lbp_encoder.lbp_conv.weight"] = torch.randn_like(sd["lbp_encoder.lbp_conv.weight"])
    load_weights(model, sd, "x")
    fixed = np.load(REF / "fixed_tensors.npz")["lbp_encoder.lbp_conv.weight"]
    assert np.array_equal(model.lbp_encoder.lbp_conv.weight.detach().numpy(), fixed)
    assert infer_config(sd).mono_encoder == "vits"


def test_gradients_reach_every_trainable_parameter_and_not_depth_anything():
    torch.manual_seed(0)
    model = StereoModel(ModelConfig(mono_encoder="vits"))
    model.load_state_dict(reference_state_dict("vits"))
    model.train()
    left, right = (x[..., :64, :96] for x in inputs_a())
    preds = model(left, right, iters=3)
    assert len(preds) == 3 + 2  # ILF iterations, registered mono depth, fused
    sum(p.abs().mean() for p in preds).backward()
    for name, p in model.named_parameters():
        if name.startswith("cnet.depth_anything.") or name == "lbp_encoder.lbp_conv.weight":
            assert not p.requires_grad and p.grad is None, name
        else:
            assert p.grad is not None and p.grad.abs().sum() > 0, f"no gradient for {name}"


def test_train_mode_guidance_is_sampled():
    model = reference_model("vits")
    model.train()
    for m in model.modules():  # keep batch norm deterministic; only the Beta sampling varies
        if isinstance(m, torch.nn.BatchNorm2d):
            m.eval()
    left, right = (x[..., :64, :96] for x in inputs_a())
    traces = []
    for seed in (1, 2):
        torch.manual_seed(seed)
        tr = {}
        with torch.no_grad():
            model(left, right, iters=2, trace=tr)
        traces.append(tr)
    g0, g1 = traces[0]["ilf_guidance_G"], traces[1]["ilf_guidance_G"]
    assert not torch.allclose(g0, g1)
    mean = traces[0]["ilf_beta_alpha"] / (traces[0]["ilf_beta_alpha"] + traces[0]["ilf_beta_beta"])
    assert not torch.allclose(g0, mean)
    assert ((g0 > 0) & (g0 < 1)).all()


def test_training_stages_return_their_predictions():
    model = reference_model("vits", train_outputs="registration").train()
    left, right = (x[..., :64, :96] for x in inputs_a())
    assert len(model(left, right, iters=2)) == 3
    model.configure(train_outputs="ilf")
    assert len(model(left, right, iters=2)) == 2


def test_bf16_autocast_stays_close_to_fp32():
    # cropped: on a CPU without bfloat16 kernels each bf16 forward costs ~25 s whatever the size (the prior
    # runs at 518 px), and 128x160 cost 80 s
    left, right = (x[..., :64, :96] for x in inputs_a())
    with torch.no_grad():
        ref = reference_model("vits")(left, right, iters=4, test_mode=True)[1]
        bf = reference_model("vits", mixed_precision=True, amp_dtype="bfloat16")(left, right, iters=4, test_mode=True)[1]
    assert bf.dtype == torch.float32
    rel = (bf - ref).abs().mean() / ref.abs().mean()
    assert rel < 0.05


def test_checkpointed_updates_give_the_same_gradients():
    """Every policy (and the old on/off switch) gives the gradients of keeping everything."""
    left, right = (x[..., :64, :96] for x in inputs_a())
    grads = []
    for ckpt in ("none", "all", "convolutions", True):
        torch.manual_seed(0)
        model = reference_model("vits", checkpoint_updates=ckpt).train()
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.eval()
        torch.manual_seed(3)
        sum(p.abs().mean() for p in model(left, right, iters=3)).backward()
        grads.append({n: p.grad.clone() for n, p in model.named_parameters() if p.grad is not None})
    for other in grads[1:]:
        assert grads[0].keys() == other.keys()
        for n in grads[0]:
            assert torch.allclose(grads[0][n], other[n], rtol=1e-4, atol=1e-6), n
    assert RunOptions(checkpoint_updates=True).checkpoint_updates == "all"
    assert RunOptions(checkpoint_updates=False).checkpoint_updates == "none"
    with pytest.raises(ValueError, match="checkpoint_updates"):
        RunOptions(checkpoint_updates="some")


def test_bf16_training_step_keeps_the_guidance_in_float32():
    model = reference_model("vits", mixed_precision=True, amp_dtype="bfloat16").train()
    left, right = (x[..., :64, :96] for x in inputs_a())
    tr = {}
    preds = model(left, right, iters=2, trace=tr)
    assert tr["ilf_guidance_G"].dtype == torch.float32 and tr["gf_conf"].dtype == torch.float32
    loss = sum(p.float().abs().mean() for p in preds)
    loss.backward()
    assert torch.isfinite(loss) and model.refinement.conf_estimate[0].weight.grad is not None


def test_compiled_update_and_fusion_keep_the_outputs_and_the_weights_names():
    """--compile (torch.compile of the GRU update block and the global fusion, in place): the same disparity
    within the float noise, the same state_dict keys, so checkpoints load either way."""
    left, right = (x[..., :64, :96] for x in inputs_a())
    model = reference_model("vits", iters=3)
    keys = list(model.state_dict())
    with torch.no_grad():
        eager = model(left, right, test_mode=True)[1]
        model.configure(compile=True)
        compiled = model(left, right, test_mode=True)[1]
    assert model.update_block._compiled_call_impl is not None and model.refinement._compiled_call_impl is not None
    assert list(model.state_dict()) == keys
    assert torch.allclose(eager, compiled, atol=1e-3, rtol=1e-4), float((eager - compiled).abs().max())


def test_folding_batch_norm_keeps_the_outputs():
    from clearstereo.model.inference import fold_batchnorm

    left, right = inputs_a()
    for name in ("vits", "raftstereo"):
        model = reference_model(name)
        with torch.no_grad():
            before = model(left, right, iters=3, test_mode=True)[1]
            fold_batchnorm(model)
            after = model(left, right, iters=3, test_mode=True)[1]
        assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in model.modules())
        assert torch.allclose(before, after, atol=1e-4 * max(1.0, float(before.abs().max())), rtol=1e-4)


def test_full_size_default_path_stays_within_the_official_noise():
    """384x1248, 32 iterations, the default run options: within a few times the official code's own 1- vs
    2-thread difference (random weights amplify rounding over 32 iterations)."""
    ref = np.load(REF / "outputs_full_vitl_iters32.npz")
    pair = load_reference_module("make_inputs").make_pair(384, 1248, seed=0)
    left, right = (torch.from_numpy(pair[k]).permute(2, 0, 1)[None].float() for k in ("left", "right"))
    model = reference_model("vitl")
    assert model.run == RunOptions()  # what predict/evaluate run by default
    with torch.no_grad():
        disp = -model(left, right, iters=32, test_mode=True)[1][0, 0].numpy()
    official, noise = ref["disp_official_2threads"], np.abs(ref["disp_official_1thread"] - ref["disp_official_2threads"]).max()
    err = np.abs(disp - official)
    assert err.max() <= 3 * noise, f"max {err.max():.2e} px vs official noise floor {noise:.2e} px"
    raft = reference_model("raftstereo")
    with torch.no_grad():
        disp_raft = -raft(left, right, iters=32, test_mode=True)[1][0, 0].numpy()
    assert np.abs(disp_raft - ref["disp_raftstereo_official_2threads"]).max() <= max(3 * noise, 1e-3)


def test_checkpoints_store_architecture_and_iterations_not_run_options(tmp_path):
    from clearstereo.model.checkpoint import load_model
    from clearstereo.model.config import Iterations

    model = StereoModel(
        ModelConfig(mono_encoder=None, hidden_dims=(32, 32, 32)), RunOptions(mixed_precision=True, iters=4), Iterations(train=3, valid=5)
    )
    save_model(model, tmp_path / "m.pth")
    loaded = load_model(tmp_path / "m.pth")
    assert loaded.cfg == model.cfg and loaded.iterations == Iterations(train=3, valid=5)
    assert loaded.run == RunOptions()  # autocast and iterations are not inherited from the file
    # an official file (no config) gets the official recipe's counts
    torch.save({f"module.{k}": v for k, v in model.state_dict().items()}, tmp_path / "official.pth")
    assert load_model(tmp_path / "official.pth", cfg=model.cfg).iterations == Iterations(train=22, valid=32)
    # clearstereo 0.1 checkpoints (a flat config with run options mixed in) still load
    state = torch.load(tmp_path / "m.pth", weights_only=True)
    state["clearstereo.model_config"] = json.dumps(
        {"mono_encoder": None, "hidden_dims": [32, 32, 32], "iters": 7, "mixed_precision": True, "channels_last_encoders": True}
    )
    torch.save(state, tmp_path / "old.pth")
    old = load_model(tmp_path / "old.pth")
    assert old.iterations.valid == 7 and old.run == RunOptions()


def test_predict_uses_the_stored_validation_iterations_and_says_so(tmp_path):
    from PIL import Image

    from clearstereo.fileio import read_pfm
    from clearstereo.model.config import Iterations
    from clearstereo.model.inference import predict_disparity

    model = reference_model("raftstereo")
    model.iterations = Iterations(train=2, valid=3)
    save_model(model, tmp_path / "m.pth")
    d = np.load(REF / "inputs_A.npz")
    for view in ("left", "right"):
        for k in range(2):  # two pairs in folders: one PFM + PNG per left image
            (tmp_path / view).mkdir(exist_ok=True)
            Image.fromarray(d[view][:, 16 * k :]).save(tmp_path / view / f"p{k}.png")
    res = run_cli(
        "predict",
        "--checkpoint",
        tmp_path / "m.pth",
        "--left",
        tmp_path / "left",
        "--right",
        tmp_path / "right",
        "--out",
        tmp_path / "out",
        "--device",
        "cpu",
    )
    assert res.returncode == 0, res.stderr
    assert "3 iterations (the checkpoint's validation iterations)" in res.stderr
    got = read_pfm(tmp_path / "out" / "p1.pfm")
    want = predict_disparity(
        model.eval(), d["left"][:, 16:].astype(np.float64), d["right"][:, 16:].astype(np.float64), 3, torch.device("cpu")
    )
    assert np.allclose(got, want, atol=1e-4) and (tmp_path / "out" / "p0.png").is_file()
