#!/usr/bin/python3
"""A checkpoint in the format of the authors' released TEACH model, and the PyTorch forward of
the released architecture on it, for tests/train/test_import_official.cpp and the bad-input
table. Run with Debian's /usr/bin/python3 (python3-torch).

The checkpoint is what PyTorch Lightning's torch.save writes: a dict with epoch, global_step,
pytorch-lightning_version, hyper_parameters (nested, num_heads and hist_frames inside) and
state_dict, whose keys are the released module names: textencoder.* (with the frozen
textencoder.text_model.* DistilBERT and the unused textencoder.motionTransEncoder.*),
motionencoder.*, motiondecoder.*, and the three *.sequence_pos_encoding.pe buffers. Random
weights on a small configuration (d 64, 2 layers, 2 heads, ff 128) over the tiny DistilBERT of
distilbert_ref.py. The modules are tests/ref/teach_model_ref.py's torch.nn reference.

  official_ckpt.py make OUT_DIR DISTILBERT_DIR [--break KIND]
      OUT_DIR/teach.ckpt, OUT_DIR/rfeats_mean.pt, OUT_DIR/rfeats_std.pt; KIND: missing-key,
      extra-key, wrong-shape, no-state-dict, truncated, other-distilbert, stats-length
  official_ckpt.py run CKPT DISTILBERT_DIR IN.json OUT.json
      IN: {"sequences": [{"texts", "frames", "W", "eps": [[latent] per action]}]}; OUT: the
      decoder's normalized features of each action ([frames, 135] flat; for an action after the
      first with W > 0, W zero frames then frames - W decoded), float64
"""
import collections
import json
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import distilbert_ref  # noqa: E402
import teach_model_ref  # noqa: E402

CFG = {"kind": "teach", "nfeats": 135, "text_dim": 32, "latent_dim": 64, "ff_size": 128, "num_layers": 2,
       "num_heads": 2, "hist_frames": 5, "dropout": 0.0}


def make(out, bert_dir, broken=None):
    torch.manual_seed(2022)
    model = teach_model_ref.Model(CFG)
    with torch.no_grad():
        for n, p in model.named_parameters():
            if n.endswith("_token"):
                p.normal_(0, 1)
    sd = collections.OrderedDict()
    for k, v in model.state_dict().items():
        sd[k] = v.clone()
        if k.startswith("textencoder.seqTransEncoder."):  # the released TextHist's unused second encoder
            sd[k.replace("seqTransEncoder", "motionTransEncoder")] = torch.randn_like(v)
    hub = distilbert_ref.read_safetensors(os.path.join(bert_dir, "model.safetensors"))
    for k, v in hub.items():
        sd["textencoder.text_model." + k] = v.clone()
    if broken == "missing-key":
        del sd["motiondecoder.final_layer.bias"]
    elif broken == "extra-key":
        sd["textencoder.emb_token"] = torch.zeros(64)
    elif broken == "wrong-shape":
        sd["motiondecoder.seqTransDecoder.layers.1.linear2.weight"] = torch.zeros(64, 127)
    elif broken == "other-distilbert":
        sd["textencoder.text_model.transformer.layer.0.ffn.lin1.weight"] += 0.01
    hp = {"modelname": "teach", "textencoder": {"latent_dim": 64, "num_heads": 2, "hist_frames": 5},
          "motiondecoder": {"num_heads": 2}, "lr": 7e-5}
    ckpt = {"epoch": 7, "global_step": 1234, "pytorch-lightning_version": "1.4.9",
            "state_dict": sd, "hyper_parameters": hp, "optimizer_states": [{"state": {}, "param_groups": []}]}
    if broken == "no-state-dict":
        del ckpt["state_dict"]
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "teach.ckpt")
    torch.save(ckpt, path)
    if broken == "truncated":
        with open(path, "rb") as f:
            data = f.read()
        with open(path, "wb") as f:
            f.write(data[: len(data) // 2])
    g = torch.Generator().manual_seed(5)
    n = 130 if broken == "stats-length" else 135
    torch.save(0.1 * torch.randn(n, generator=g), os.path.join(out, "rfeats_mean.pt"))
    torch.save(0.5 + torch.rand(n, generator=g), os.path.join(out, "rfeats_std.pt"))
    print(path)


def run(ckpt_path, bert_dir, src, dst):
    ckpt = torch.load(ckpt_path)
    sd = {k: v for k, v in ckpt["state_dict"].items()
          if not k.startswith(("textencoder.text_model.", "textencoder.motionTransEncoder."))}
    model = teach_model_ref.Model(CFG)
    missing, unexpected = model.load_state_dict(sd, strict=False)
    assert not missing and not unexpected, (missing, unexpected)
    model = model.double().eval()
    bcfg = json.load(open(os.path.join(bert_dir, "config.json")))
    ids = distilbert_ref.load_vocab(os.path.join(bert_dir, "vocab.txt"))
    bert = distilbert_ref.DistilBert(bcfg, len(ids)).double()
    bert.load_hub({k[len("textencoder.text_model."):]: v for k, v in ckpt["state_dict"].items()
                   if k.startswith("textencoder.text_model.")})
    P = CFG["hist_frames"]
    out = []
    with torch.no_grad():
        for seq in json.load(open(src))["sequences"]:
            W, feats, prev = seq["W"], [], None
            for i, (text, frames) in enumerate(zip(seq["texts"], seq["frames"])):
                tokens = bert(distilbert_ref.tokenize(text, ids, bcfg["max_position_embeddings"]))[None]
                mask = torch.ones(1, tokens.shape[1], dtype=torch.bool)
                past = None if prev is None else prev[:, -P:]
                mu, logvar = model.textencoder(tokens, mask, past)
                z = mu + logvar.exp().pow(0.5) * torch.tensor(seq["eps"][i], dtype=torch.float64)[None]
                gap = W if i > 0 else 0
                x = model.motiondecoder(z, [frames - gap])  # [1, F, 135]
                prev = x
                full = torch.cat([torch.zeros(1, gap, x.shape[2], dtype=x.dtype), x], 1)
                feats.append(full[0].reshape(-1).tolist())
            out.append(feats)
    json.dump(out, open(dst, "w"))


def main():
    a = sys.argv[1:]
    if len(a) >= 3 and a[0] == "make":
        make(a[1], a[2], a[4] if len(a) == 5 and a[3] == "--break" else None)
    elif len(a) == 5 and a[0] == "run":
        run(*a[1:])
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main()
