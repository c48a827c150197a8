#!/usr/bin/python3
"""Independent torch.nn reference of the TEACH / TEMOS modules and of TEACH's training loss,
for tests/model/test_model_reference.cpp. Run with Debian's /usr/bin/python3 (python3-torch).

Written from DEFINITIONS §4 (model) and §5 (training) and from the behaviour of the authors'
released modules (athn-nik/teach: TextHist, ActorAgnosticEncoder/Decoder, PositionalEncoding,
TeachComputeLosses; TEMOS's DistilBERT + transformer text encoder), not from the C++. The
parameter names are those of the released modules, which the C++ reproduces one to one.

  teach_model_ref.py run IN.npz OUT.npz     forward + loss + gradients (float64, deterministic)
  teach_model_ref.py shapes IN.npz OUT.npz  only the parameter names and shapes of a config

IN members
  cfg/kind                       0-d unicode, "teach" or "temos"
  cfg/{nfeats,text_dim,latent_dim,ff_size,num_layers,num_heads,hist_frames}   0-d int64
  cfg/dropout                    0-d float (must be 0: the reference has no randomness)
  cfg/w_{recons,kl,latent}       optional 0-d floats (default DEFINITIONS §5: 1, 1e-5, 1e-5)
  cfg/w_recons_text              optional 0-d float: the text branch's reconstruction, times
                                 w_recons (default 1, released; train config text_recons_weight)
  cfg/w_velocity                 optional 0-d float: above 0, adds velocity_{text,motion}_i, the
                                 smooth L1 of the frame differences (train config velocity_weight)
  param/<name>                   every parameter, by its released name
  text_0 [B,L0,text_dim], mask_0 [B,L0] (u1/bool, 1 = token), motion_0 [B,T0,nfeats], len_0 [B]
  text_1, mask_1, motion_1, len_1                                   (TEACH only)
  eps/text_0, eps/motion_0 [B,latent] (and eps/text_1, eps/motion_1 for TEACH): the standard
                                 normal noise of z = mu + sigma * eps

OUT members
  param_names                    sorted names of this reference's parameters
  param_errors                   messages for missing / unexpected / misshapen parameters
                                 (when not empty nothing else is written)
  shape/<name>                   (shapes mode) int64 shape of each parameter
  text_i/{mu,logvar}, motion_i/{mu,logvar}, z/text_i, z/motion_i   encoders and samples
  past_1                         [B,P,nfeats] the hist frames given to text 1 (TEACH)
  out/text_i, out/motion_i       decoder outputs [B,max(len_i),nfeats], padded frames zero
  loss/<term>                    every unweighted term and the weighted "total"
  grad/<name>                    d total / d parameter
"""
import math
import sys

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

INT_KEYS = ("nfeats", "text_dim", "latent_dim", "ff_size", "num_layers", "num_heads", "hist_frames")


class SinusoidalPE(nn.Module):
    """Added to [S, B, D] inputs from position 0. Built in float32 like the released module,
    then cast with the module (so the table is the same numbers in every dtype)."""

    def __init__(self, d, dropout, max_len=5000):
        super().__init__()
        pos = torch.arange(max_len, dtype=torch.float32)[:, None]
        freq = torch.exp(torch.arange(0, d, 2, dtype=torch.float32) * (-math.log(10000.0) / d))
        table = torch.zeros(max_len, d)
        table[:, 0::2] = torch.sin(pos * freq)
        table[:, 1::2] = torch.cos(pos * freq)
        self.register_buffer("pe", table[:, None, :])
        self.dropout = nn.Dropout(dropout)

    def forward(self, x):
        return self.dropout(x + self.pe[: x.shape[0]])


def encoder_stack(cfg):
    layer = nn.TransformerEncoderLayer(cfg["latent_dim"], cfg["num_heads"], cfg["ff_size"],
                                       cfg["dropout"], activation="gelu")
    return nn.TransformerEncoder(layer, cfg["num_layers"])


def decoder_stack(cfg):
    layer = nn.TransformerDecoderLayer(cfg["latent_dim"], cfg["num_heads"], cfg["ff_size"],
                                       cfg["dropout"], activation="gelu")
    return nn.TransformerDecoder(layer, cfg["num_layers"])


def tokens(vec, batch):
    """A learned [D] vector as one [1, B, D] sequence position."""
    return vec[None, None, :].expand(1, batch, vec.shape[0])


class TextEncoder(nn.Module):
    """TEACH: [mu, logvar, past (P tokens), SEP, text]; PE on the text tokens from 0 and on the
    past frames from 0; the past frames first go alone (no mask) through the same transformer.
    TEMOS: [mu, logvar, text], PE over the whole sequence."""

    def __init__(self, cfg):
        super().__init__()
        d = cfg["latent_dim"]
        self.teach = cfg["kind"] == "teach"
        self.projection = nn.Sequential(nn.ReLU(), nn.Linear(cfg["text_dim"], d))
        self.mu_token = nn.Parameter(torch.zeros(d))
        self.logvar_token = nn.Parameter(torch.zeros(d))
        if self.teach:
            self.seperation_token = nn.Parameter(torch.zeros(d))
            self.skel_embedding = nn.Linear(cfg["nfeats"], d)
        self.sequence_pos_encoding = SinusoidalPE(d, cfg["dropout"])
        self.seqTransEncoder = encoder_stack(cfg)

    def forward(self, text, mask, past=None):
        words = self.projection(text).permute(1, 0, 2)  # [L, B, D]
        batch = words.shape[1]
        head = [tokens(self.mu_token, batch), tokens(self.logvar_token, batch)]
        if self.teach:
            words = self.sequence_pos_encoding(words)
            if past is not None:
                hist = self.sequence_pos_encoding(self.skel_embedding(past).permute(1, 0, 2))
                head.append(self.seqTransEncoder(hist))
            head.append(tokens(self.seperation_token, batch))
            seq = torch.cat(head + [words], 0)
        else:
            seq = self.sequence_pos_encoding(torch.cat(head + [words], 0))
        n_extra = seq.shape[0] - words.shape[0]
        keep = torch.cat([torch.ones(batch, n_extra, dtype=torch.bool), mask], 1)
        out = self.seqTransEncoder(seq, src_key_padding_mask=~keep)
        return out[0], out[1]


def length_mask(lengths, max_len):
    return torch.arange(max_len)[None, :] < torch.as_tensor(lengths)[:, None]


class MotionEncoder(nn.Module):
    """[mu, logvar, embedded frames], PE over the whole sequence, padded frames masked."""

    def __init__(self, cfg):
        super().__init__()
        d = cfg["latent_dim"]
        self.skel_embedding = nn.Linear(cfg["nfeats"], d)
        self.mu_token = nn.Parameter(torch.zeros(d))
        self.logvar_token = nn.Parameter(torch.zeros(d))
        self.sequence_pos_encoding = SinusoidalPE(d, cfg["dropout"])
        self.seqTransEncoder = encoder_stack(cfg)

    def forward(self, feats, lengths):
        batch, frames, _ = feats.shape
        x = self.skel_embedding(feats).permute(1, 0, 2)
        seq = torch.cat([tokens(self.mu_token, batch), tokens(self.logvar_token, batch), x], 0)
        seq = self.sequence_pos_encoding(seq)
        keep = torch.cat([torch.ones(batch, 2, dtype=torch.bool), length_mask(lengths, frames)], 1)
        out = self.seqTransEncoder(seq, src_key_padding_mask=~keep)
        return out[0], out[1]


class MotionDecoder(nn.Module):
    """Queries = zeros + PE(0..F-1), memory = z alone, padding mask, no causal mask."""

    def __init__(self, cfg):
        super().__init__()
        d = cfg["latent_dim"]
        self.sequence_pos_encoding = SinusoidalPE(d, cfg["dropout"])
        self.seqTransDecoder = decoder_stack(cfg)
        self.final_layer = nn.Linear(d, cfg["nfeats"])

    def forward(self, z, lengths):
        frames = int(max(lengths))
        keep = length_mask(lengths, frames)  # [B, F]
        queries = self.sequence_pos_encoding(torch.zeros(frames, z.shape[0], z.shape[1], dtype=z.dtype))
        out = self.seqTransDecoder(tgt=queries, memory=z[None], tgt_key_padding_mask=~keep)
        out = self.final_layer(out).permute(1, 0, 2)  # [B, F, nfeats]
        return out * keep[:, :, None].to(out.dtype)


class Model(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        self.textencoder = TextEncoder(cfg)
        self.motionencoder = MotionEncoder(cfg)
        self.motiondecoder = MotionDecoder(cfg)


def normal(mu, logvar):
    return torch.distributions.Normal(mu, logvar.exp().pow(0.5))


def kl_mean(q, p):
    return torch.distributions.kl_divergence(q, p).mean()


def recons(pred, target, lengths):
    """Smooth L1 (beta 1) over each sequence's own frames and all features, then batch mean."""
    per_seq = [F.smooth_l1_loss(pred[b, :n], target[b, :n], reduction="mean") for b, n in enumerate(lengths)]
    return torch.stack(per_seq).mean()


def scalar(a):
    return a.reshape(()).item()


def read_cfg(z):
    cfg = {"kind": str(z["cfg/kind"].reshape(()))}
    for k in INT_KEYS:
        cfg[k] = int(scalar(z["cfg/" + k]))
    cfg["dropout"] = float(scalar(z["cfg/dropout"])) if "cfg/dropout" in z.files else 0.0
    if cfg["kind"] not in ("teach", "temos"):
        raise SystemExit(f"unknown kind {cfg['kind']!r}")
    return cfg


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("run", "shapes"):
        raise SystemExit(__doc__)
    mode, src, dst = sys.argv[1:]
    torch.manual_seed(0)  # only the placeholder init; every parameter is overwritten in "run"
    z = np.load(src, allow_pickle=False)
    cfg = read_cfg(z)
    model = Model(cfg)
    names = sorted(n for n, _ in model.named_parameters())
    out = {"param_names": np.array(names, dtype=str)}

    if mode == "shapes":
        for n, p in model.named_parameters():
            out["shape/" + n] = np.array(p.shape, dtype=np.int64)
        np.savez(dst, **out)
        return

    if cfg["dropout"] != 0.0:
        raise SystemExit("the reference is deterministic: dropout must be 0")
    model = model.double()
    given = {k[len("param/"):] for k in z.files if k.startswith("param/")}
    errors = [f"missing in the input: {n}" for n in names if n not in given]
    errors += [f"not a reference parameter: {n}" for n in sorted(given - set(names))]
    params = dict(model.named_parameters())
    for n in sorted(given & set(names)):
        a = z["param/" + n]
        if tuple(a.shape) != tuple(params[n].shape):
            errors.append(f"{n}: shape {tuple(a.shape)} given, {tuple(params[n].shape)} expected")
    out["param_errors"] = np.array(errors, dtype=str) if errors else np.zeros((0,), dtype="<U1")
    if errors:
        np.savez(dst, **out)
        return
    with torch.no_grad():
        for n, p in params.items():
            p.copy_(torch.from_numpy(z["param/" + n].astype(np.float64)))
    model.train()  # dropout 0: identical to eval; keeps torch off its inference fast path

    w = {k: float(scalar(z["cfg/w_" + k])) if "cfg/w_" + k in z.files else d
         for k, d in (("recons", 1.0), ("kl", 1e-5), ("latent", 1e-5), ("recons_text", 1.0), ("velocity", 0.0))}
    f8 = lambda k: torch.from_numpy(z[k].astype(np.float64))
    msk = lambda k: torch.from_numpy(z[k].astype(bool))
    lens = lambda k: [int(v) for v in z[k].reshape(-1)]
    P = cfg["hist_frames"]
    teach = cfg["kind"] == "teach"
    actions = (0, 1) if teach else (0,)

    res = {}
    terms = {}
    total = 0.0
    for i in actions:
        text, mask, motion, n = f8(f"text_{i}"), msk(f"mask_{i}"), f8(f"motion_{i}"), lens(f"len_{i}")
        past = None
        if i == 1:
            prev, prev_len = res["out/text_0"], lens("len_0")
            # the model's own last P frames of action 0, each sample at its own length
            past = torch.stack([prev[b, m - P:m] for b, m in enumerate(prev_len)])
            res["past_1"] = past
        mu_t, lv_t = model.textencoder(text, mask, past)
        mu_m, lv_m = model.motionencoder(motion, n)
        q_t, q_m = normal(mu_t, lv_t), normal(mu_m, lv_m)
        z_t = mu_t + q_t.scale * f8(f"eps/text_{i}")
        z_m = mu_m + q_m.scale * f8(f"eps/motion_{i}")
        x_t = model.motiondecoder(z_t, n)
        x_m = model.motiondecoder(z_m, n)
        res.update({f"text_{i}/mu": mu_t, f"text_{i}/logvar": lv_t, f"motion_{i}/mu": mu_m,
                    f"motion_{i}/logvar": lv_m, f"z/text_{i}": z_t, f"z/motion_{i}": z_m,
                    f"out/text_{i}": x_t, f"out/motion_{i}": x_m})
        ref = torch.distributions.Normal(torch.zeros_like(mu_t), torch.ones_like(mu_t))
        t = {f"recons_text_{i}": recons(x_t, motion, n),
             f"recons_motion_{i}": recons(x_m, motion, n),
             f"kl_text_motion_{i}": kl_mean(q_t, q_m),
             f"kl_motion_text_{i}": kl_mean(q_m, q_t),
             f"kl_text_{i}": kl_mean(q_t, ref),
             f"kl_motion_{i}": kl_mean(q_m, ref),
             f"latent_{i}": F.smooth_l1_loss(z_t, z_m, reduction="mean")}
        if w["velocity"] > 0:
            d = lambda x: x[:, 1:] - x[:, :-1]
            steps = [m - 1 for m in n]
            t[f"velocity_text_{i}"] = recons(d(x_t), d(motion), steps)
            t[f"velocity_motion_{i}"] = recons(d(x_m), d(motion), steps)
        for k, v in t.items():
            weight = (w["recons"] if k.startswith("recons") else w["kl"] if k.startswith("kl") else
                      w["velocity"] if k.startswith("velocity") else w["latent"])
            if k.startswith("recons_text"):
                weight *= w["recons_text"]
            total = total + weight * v
        terms.update(t)
    terms["total"] = total
    total.backward()

    for k, v in res.items():
        out[k] = v.detach().numpy()
    for k, v in terms.items():
        out["loss/" + k] = v.detach().numpy()
    for n, p in params.items():
        g = p.grad if p.grad is not None else torch.zeros_like(p)
        out["grad/" + n] = g.numpy()
    np.savez(dst, **out)


if __name__ == "__main__":
    main()
