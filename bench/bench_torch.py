#!/usr/bin/python3
"""The same model in PyTorch eager (the torch.nn reference of tests/ref/teach_model_ref.py),
timed like bench_generate: generation (model only, synthetic 8-token text features) and one
training step. Run with Debian's /usr/bin/python3 (python3-torch).

  bench_torch.py gen WEIGHTS.npz METHOD K [RUNS]      METHOD: teach | joint
  bench_torch.py train WEIGHTS.npz [BATCH FRAMES RUNS]

WEIGHTS.npz comes from `bench_generate train --dump DIR` (parameters by released name + cfg).
Prints one JSON object.
"""
import importlib.util
import json
import os
import resource
import sys
import time

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("ref", os.path.join(HERE, "..", "tests", "ref", "teach_model_ref.py"))
ref = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ref)

TOKENS = 8


def load(path):
    z = np.load(path)
    c = json.loads(str(z["cfg"]))
    cfg = {k: int(c[k]) for k in ref.INT_KEYS}
    cfg["kind"], cfg["dropout"] = c["kind"], float(c["dropout"])
    model = ref.Model(cfg)
    with torch.no_grad():
        for n, p in model.named_parameters():
            p.copy_(torch.from_numpy(z["param/" + n]))
    return model, cfg


def summary(v):
    v = sorted(v)
    q = lambda p: v[int(p * (len(v) - 1) + 0.5)]
    return {"median": q(0.5), "p25": q(0.25), "p75": q(0.75), "min": v[0], "max": v[-1], "runs": len(v)}


def timed(fn, runs):
    """fn's wall times after two warm-up calls."""
    t = []
    for r in range(-2, runs):
        t0 = time.perf_counter()
        fn()
        if r >= 0:
            t.append(time.perf_counter() - t0)
    return summary(t)


def gen(model, cfg, method, k, runs):
    model.eval()
    g = torch.Generator().manual_seed(7)
    text = torch.randn(1, TOKENS, 512, generator=g)
    mask = torch.ones(1, TOKENS, dtype=torch.bool)
    P, W, frames, d = cfg["hist_frames"], 8, 60, cfg["latent_dim"]

    def once():
        with torch.no_grad():
            if method == "joint":
                mu, lv = model.textencoder(text, mask)  # 8 tokens, as the C++ synthetic encoder
                z = mu + lv.exp().sqrt() * torch.randn(1, d)
                return model.motiondecoder(z, [frames * k])
            past, outs = None, []
            for i in range(k):
                mu, lv = model.textencoder(text, mask, past)
                z = mu + lv.exp().sqrt() * torch.randn(1, d)
                n = frames - (W if i > 0 else 0)
                f = model.motiondecoder(z, [n])
                if i > 0:
                    f = torch.cat([torch.zeros(1, W, f.shape[2]), f], 1)
                past = f[:, -P:]
                outs.append(f)
            return torch.cat(outs, 1)

    return {"mode": "gen", "method": method, "k": k, "model": timed(once, runs)}


def train(model, cfg, batch, frames, runs):
    model.train()
    g = torch.Generator().manual_seed(3)
    teach = cfg["kind"] == "teach"
    d, P = cfg["latent_dim"], cfg["hist_frames"]
    acts = [(frames // 2, frames - frames // 2)] if teach else [(frames,)]
    lens = acts[0]
    data = [(torch.randn(batch, TOKENS, 512, generator=g), torch.ones(batch, TOKENS, dtype=torch.bool),
             torch.randn(batch, n, 135, generator=g), [n] * batch) for n in lens]
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    std = torch.distributions.Normal(torch.zeros(batch, d), torch.ones(batch, d))

    def step():
        opt.zero_grad()
        total, prev = 0.0, None
        for i, (text, mask, motion, n) in enumerate(data):
            past = prev[:, -P:] if (teach and i == 1) else None
            mu_t, lv_t = model.textencoder(text, mask, past)
            mu_m, lv_m = model.motionencoder(motion, n)
            q_t, q_m = ref.normal(mu_t, lv_t), ref.normal(mu_m, lv_m)
            z_t, z_m = q_t.rsample(), q_m.rsample()
            out_t, out_m = model.motiondecoder(z_t, n), model.motiondecoder(z_m, n)
            prev = out_t
            total = total + ref.recons(out_t, motion, n) + ref.recons(out_m, motion, n)
            total = total + 1e-5 * (ref.kl_mean(q_t, q_m) + ref.kl_mean(q_m, q_t) + ref.kl_mean(q_t, std) + ref.kl_mean(q_m, std))
            total = total + 1e-5 * torch.nn.functional.smooth_l1_loss(z_t, z_m)
        total.backward()
        opt.step()

    return {"mode": "train", "kind": cfg["kind"], "batch": batch, "frames": frames, "step": timed(step, runs)}


def main():
    torch.set_num_threads(int(os.environ.get("TEACH_THREADS", os.cpu_count())))
    mode, path = sys.argv[1], sys.argv[2]
    model, cfg = load(path)
    if mode == "gen":
        out = gen(model, cfg, sys.argv[3], int(sys.argv[4]), int(sys.argv[5]) if len(sys.argv) > 5 else 10)
    elif mode == "train":
        a = [int(x) for x in sys.argv[3:6]] or [16, 100, 10]
        out = train(model, cfg, *a)
    else:
        raise SystemExit(__doc__)
    out["threads"] = torch.get_num_threads()
    out["torch"] = torch.__version__
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(out))


if __name__ == "__main__":
    main()
