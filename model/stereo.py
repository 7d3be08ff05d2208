"""The stereo network: RAFT-Stereo, optionally with the fused monocular prior (ME + ILF + GF, ICCV 2025).

Sign convention as upstream: predictions are "flow" x_right - x_left = -disparity. Inputs are RGB 0..255,
(B, 3, H, W) with H, W multiples of 32 (pad outside, see `model.padding`).
"""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass
from functools import partial

import torch
import torch.nn as nn
from torch.utils.checkpoint import checkpoint

from clearstereo.model.config import Iterations, ModelConfig, RunOptions
from clearstereo.model.corr import make_corr
from clearstereo.model.fusion import BetaModulator, GlobalFusion, LBPEncoder
from clearstereo.model.layers import BasicEncoder, MultiBasicEncoder
from clearstereo.model.update import MultiUpdateBlock, convex_upsample


def _keep_convolutions(ctx, op, *args, **kwargs):
    """Selective checkpointing policy: store what a convolution computed, recompute everything else."""
    from torch.utils.checkpoint import CheckpointPolicy

    if op in (torch.ops.aten.convolution.default, torch.ops.aten.mkldnn_convolution.default):
        return CheckpointPolicy.MUST_SAVE
    return CheckpointPolicy.PREFER_RECOMPUTE


def _checkpoint_context(policy: str) -> dict:
    if policy != "convolutions":
        return {}
    from torch.utils.checkpoint import create_selective_checkpoint_contexts

    return {"context_fn": partial(create_selective_checkpoint_contexts, _keep_convolutions)}


@dataclass
class _Encoded:
    """What the encoders give the iterations, once per pair."""

    net: list  # GRU hidden states per level
    inp: list  # the context's gate contributions per level (z, r, q)
    corr_fn: object  # coords (B, 1, H, W) -> correlation features
    coords0: torch.Tensor  # pixel x (and y for RAFT-Stereo) at 1/4 resolution
    mono_depth: torch.Tensor | None
    lbp_depth: torch.Tensor | None
    device: torch.device


class StereoModel(nn.Module):
    def __init__(self, cfg: ModelConfig | None = None, run: RunOptions | None = None, iterations: Iterations | None = None):
        super().__init__()
        self.cfg = cfg = cfg or ModelConfig()
        self.run = run or RunOptions()
        self.iterations = iterations or Iterations()  # saved with checkpoints; predict/evaluate default to .valid
        if self.run.train_outputs != "fusion" and not (cfg.fused and cfg.global_fusion):
            raise ValueError("train_outputs: only the fused model with global fusion has registration/fusion stages")
        hd = list(cfg.hidden_dims)
        factor = 2**cfg.n_downsample
        if cfg.fused:
            from clearstereo.model.mono import MonoContextEncoder

            self.cnet = MonoContextEncoder(cfg.mono_encoder, hd, cfg.context_norm)
        else:
            self.cnet = MultiBasicEncoder([hd, hd], cfg.context_norm, cfg.n_downsample)
        self.update_block = MultiUpdateBlock(hd, cfg.corr_planes, cfg.n_gru_layers, flow_channels=1 if cfg.fused else 2, factor=factor)
        if cfg.fused:
            self.lbp_encoder = LBPEncoder(cfg.lbp_offsets)
            self.modulater = BetaModulator(len(cfg.lbp_offsets), cfg.context_norm)
        self.context_zqr_convs = nn.ModuleList(nn.Conv2d(hd[i], hd[i] * 3, 3, padding=1) for i in range(cfg.n_gru_layers))
        if cfg.fused:
            self.refinement = GlobalFusion(hd[2], cfg.corr_planes, factor)
        self.fnet = BasicEncoder(256, "instance", cfg.n_downsample)

    def configure(self, **options) -> StereoModel:
        """Replace run options (iters, corr_implementation, mixed_precision, ...); the weights are untouched."""
        from clearstereo.schema import from_dict, to_dict

        self.run = from_dict(RunOptions, {**to_dict(self.run), **options}, "run options")
        return self

    def _compile(self) -> None:
        """In place (nn.Module.compile), so state_dict keys and checkpoints stay as they are."""
        for name in ("update_block", "refinement"):
            module = getattr(self, name, None)
            if module is not None and getattr(module, "_compiled_call_impl", None) is None:
                module.compile()

    def _autocast(self, device: torch.device):
        if not self.run.mixed_precision:
            return nullcontext()
        return torch.autocast(device.type, dtype=getattr(torch, self.run.amp_dtype))

    @staticmethod
    def _fp32(device: torch.device):
        return torch.autocast(device.type, enabled=False)

    def forward(
        self,
        image1: torch.Tensor,
        image2: torch.Tensor,
        iters: int | None = None,
        test_mode: bool = False,
        flow_init: torch.Tensor | None = None,
        trace: dict | None = None,
    ):
        """test_mode: (low-res disparity before GF, full-res final prediction), both flow sign.
        Otherwise: the list of full-res predictions the loss reads (ILF iterations, then the registered mono
        depth and the fused result, as `run.train_outputs` says). `trace`, when given, receives internals."""
        cfg, run = self.cfg, self.run
        iters = iters or run.iters
        if run.compile:
            self._compile()
        enc = self._encode(image1, image2, trace)
        coords1, net, predictions, dist = self._iterate(enc, iters, test_mode, flow_init, trace)
        disp_lowres = coords1 - enc.coords0
        if not (cfg.fused and cfg.global_fusion):
            return (disp_lowres, predictions[-1]) if test_mode else predictions
        if self.training and run.train_outputs == "ilf":
            return predictions
        up_registered, up_fused = self._global_fusion(enc, disp_lowres, coords1, net[0], dist, trace)
        if test_mode:
            return disp_lowres, up_fused
        outputs = predictions + [up_registered]
        if self.training and run.train_outputs == "registration":
            return outputs
        return outputs + [up_fused]

    def _encode(self, image1: torch.Tensor, image2: torch.Tensor, trace: dict | None) -> _Encoded:
        """Context (with the mono prior), features and the correlation pyramid: everything computed once per pair."""
        cfg, run = self.cfg, self.run
        fmt = torch.channels_last if run.channels_last_encoders else torch.contiguous_format
        image1 = (2 * (image1 / 255.0) - 1.0).contiguous(memory_format=fmt)
        image2 = (2 * (image2 / 255.0) - 1.0).contiguous(memory_format=fmt)
        mono_depth = lbp_depth = None
        with self._autocast(image1.device):
            if cfg.fused:
                cnet_list, mono_depth = self.cnet(image1, trace)
                mono_depth = mono_depth.contiguous()
            else:
                cnet_list = self.cnet(image1)
            fmap1, fmap2 = (f.contiguous() for f in self.fnet([image1, image2]))
            net = [torch.tanh(x[0]).contiguous() for x in cnet_list][: cfg.n_gru_layers]
            inp = [torch.relu(x[1]).contiguous() for x in cnet_list][: cfg.n_gru_layers]
            # Context contributions to the GRU gates, computed once per pair rather than every iteration.
            inp = [list(conv(i).split(conv.out_channels // 3, dim=1)) for i, conv in zip(inp, self.context_zqr_convs)]
        corr_fn = make_corr(run.corr_implementation, fmap1.float(), fmap2.float(), cfg.corr_levels, cfg.corr_radius)
        n, _, h, w = net[0].shape
        xs = torch.arange(w, device=image1.device, dtype=torch.float32).view(1, 1, 1, w).expand(n, 1, h, w)
        if cfg.fused:
            coords0 = xs
            with self._fp32(image1.device):
                lbp_depth = self.lbp_encoder(mono_depth)
            if trace is not None:
                trace["lbp_depth"] = lbp_depth
        else:
            ys = torch.arange(h, device=image1.device, dtype=torch.float32).view(1, 1, h, 1).expand(n, 1, h, w)
            coords0 = torch.cat([xs, ys], dim=1)
        return _Encoded(net, inp, corr_fn, coords0, mono_depth, lbp_depth, image1.device)

    def _iterate(self, enc: _Encoded, iters: int, test_mode: bool, flow_init, trace: dict | None):
        """The GRU iterations, each re-weighted by the ILF guidance (fused model): (coords1, hidden states,
        the up-sampled predictions the caller reads, the last guidance distribution or None)."""
        cfg, device = self.cfg, enc.device
        gf = cfg.fused and cfg.global_fusion
        net, coords1 = enc.net, enc.coords0.clone()
        if flow_init is not None:
            coords1 = coords1 + flow_init
        predictions, steps, dist = [], [], None
        for t in range(iters):
            coords1 = coords1.detach()
            corr = enc.corr_fn(coords1)
            flow = coords1 - enc.coords0
            if cfg.fused:
                dist, guidance, lbp_disp = self._guidance(flow, enc.lbp_depth)
            # Test mode reads only the last iteration's up-sampling, and with GF not even that (GF has its own
            # mask): skipping the mask head where unused saves ~10% of the time at equal outputs.
            with_mask = not test_mode or (t == iters - 1 and not gf)
            net, up_mask, delta = self._update(net, enc.inp, corr, flow, with_mask, device)
            delta = delta.float()
            if cfg.fused:
                weight = cfg.modulation_weight(t, iters)
                if trace is not None:
                    steps.append(
                        {
                            "ilf_disp_lowres_before_iter": flow,
                            "ilf_lbp_disp": lbp_disp,
                            "ilf_beta_alpha": dist.concentration1,
                            "ilf_beta_beta": dist.concentration0,
                            "ilf_guidance_G": guidance,
                            "ilf_delta_raw": delta,
                            "ilf_modulation_weight": torch.tensor(weight),
                        }
                    )
                delta = delta * (1 + guidance * weight)
            else:
                delta = torch.cat([delta[:, :1], torch.zeros_like(delta[:, 1:])], dim=1)  # no vertical motion
            coords1 = coords1 + delta
            if test_mode and (t < iters - 1 or gf):
                continue
            predictions.append(convex_upsample(coords1 - enc.coords0, up_mask.float(), 2**cfg.n_downsample)[:, :1])
        if trace is not None and steps:
            for k in steps[0]:
                trace[k] = torch.stack([s[k] for s in steps])
        return coords1, net, predictions, dist

    def _guidance(self, flow: torch.Tensor, lbp_depth: torch.Tensor):
        """ILF: the local ordering maps of the disparity against the mono depth's, as a Beta distribution of
        the guidance G (sampled in training, its mean in eval). Float32 even under an outer autocast."""
        with self._fp32(flow.device):
            lbp_disp = self.lbp_encoder(flow)
            alpha, beta = self.modulater(lbp_disp, lbp_depth)
            dist = torch.distributions.Beta(alpha, beta, validate_args=False)  # NaN must reach the loss check
            guidance = dist.rsample() if self.training else dist.mean
        return dist, guidance, lbp_disp

    def _update(self, net: list, inp: list, corr: torch.Tensor, flow: torch.Tensor, with_mask: bool, device: torch.device):
        """One GRU update (checkpointed in training when run.checkpoint_updates says so)."""
        with self._autocast(device):
            flow = flow.to(net[0].dtype)
            policy = self.run.checkpoint_updates
            if policy != "none" and self.training and torch.is_grad_enabled():
                return checkpoint(self.update_block, net, inp, corr, flow, use_reentrant=False, **_checkpoint_context(policy))
            return self.update_block(net, inp, corr, flow, with_mask)

    def _global_fusion(
        self, enc: _Encoded, disp_lowres: torch.Tensor, coords1: torch.Tensor, hidden: torch.Tensor, dist, trace: dict | None
    ):
        """GF at 1/4 resolution in positive-disparity sign: the mono depth registered to the disparity, fused
        by confidence; both up-sampled (flow sign)."""
        factor = 2**self.cfg.n_downsample
        with self._fp32(enc.device):
            d = -disp_lowres
            reg = self.refinement.register(d, enc.mono_depth)
            fus = self.refinement.fuse(d, reg["registered"], enc.corr_fn(coords1), hidden.float(), dist.mean, dist.variance)
            up_registered = convex_upsample(-reg["registered"], fus["mask"], factor)
            up_fused = convex_upsample(-fus["fused"], fus["mask"], factor)
        if trace is not None:
            trace.update(
                gf_scale_a=reg["scale"],
                gf_shift_b=reg["shift"],
                gf_depth_registered_lowres=reg["registered"],
                gf_conf_logit=fus["conf_logit"],
                gf_conf=fus["conf"],
                gf_disp_fused_lowres=fus["fused"],
                gf_up_mask=fus["mask"],
                depth_registered_up=-up_registered,
            )
        return up_registered, up_fused
