#!/usr/bin/python3
"""A tiny DistilBERT in the model hub's file layouts, and an independent reference of its
tokenizer and forward pass, for tests/text/test_distilbert.cpp and the bad-input table.
Run with Debian's /usr/bin/python3 (python3-torch, numpy).

Written from the published algorithms, not from the C++:
  tokenizer: BERT's uncased basic tokenization as transformers' fast tokenizer (the Rust
    `tokenizers` BertNormalizer: clean text, pad CJK ideographs, NFD + drop Mn, lower-case;
    BertPreTokenizer: split at whitespace and punctuation), greedy longest-match WordPiece
    (## continuations, [UNK] for a word with an uncovered position or over 100 characters),
    [CLS] ... [SEP], cut to max_position_embeddings;
  model: transformers' DistilBertModel (embeddings + positions + LayerNorm(1e-12); per layer
    multi-head self-attention with separate q/k/v/out Linear, post-norm; erf-GELU FFN,
    post-norm), in plain torch.nn, float64.

  distilbert_ref.py make DIR [--break KIND]
      DIR/safetensors/{config.json,vocab.txt,model.safetensors} and
      DIR/bin/{config.json,vocab.txt,pytorch_model.bin} (a DistilBertForMaskedLM-style state
      dict: "distilbert." prefix, vocab_* head, an int64 position_ids buffer), same weights.
      KIND breaks DIR/safetensors for the bad-input table: wrong-vocab, no-unk, missing-key,
      wrong-shape, truncated, truncated-bin (DIR/bin, without model.safetensors), bin-not-zip.
  distilbert_ref.py tokenize VOCAB.txt STRINGS.json      ids per string (JSON on stdout)
  distilbert_ref.py forward DIR STRINGS.json OUT.json    ids and last hidden states
"""
import collections
import json
import math
import os
import struct
import sys
import unicodedata

import numpy as np
import torch
from torch import nn

CONFIG = {"activation": "gelu", "architectures": ["DistilBertForMaskedLM"], "attention_dropout": 0.1,
          "dim": 32, "dropout": 0.1, "hidden_dim": 64, "initializer_range": 0.02,
          "max_position_embeddings": 40, "model_type": "distilbert", "n_heads": 4, "n_layers": 2,
          "pad_token_id": 0, "sinusoidal_pos_embds": False, "tie_weights_": True}

WORDS = ["the", "a", "person", "walk", "walks", "run", "jump", "wave", "hello", "turn", "around", "sit", "down",
         "kick", "cafe", "naive", "resume", "un", "over", "left", "right", "hand", "arm", "dance", "stand",
         "still", "back", "forward", "slowly", "e", "mail", "don", "t", "u", "s", "1", "2", "10", "走", "跑", "人",
         "σ", "ς", "αβ", "при", "вет", "i", "ｗ"]
PIECES = ["##ing", "##s", "##ed", "##er", "##ly", "##ward", "##s", "##able", "##believ", "##ance", "##0", "##ｗ"]


def vocab():
    v = ["[PAD]"] + [f"[unused{i}]" for i in range(3)] + ["[UNK]", "[CLS]", "[SEP]", "[MASK]"]
    v += [chr(c) for c in range(33, 127) if not chr(c).isalnum()]
    v += [chr(c) for c in range(ord("a"), ord("z") + 1)] + ["##" + chr(c) for c in range(ord("a"), ord("z") + 1)]
    v += [str(d) for d in range(10)] + ["##" + str(d) for d in range(10)]
    v += ["ᄒ", "##ᅡ", "##ᆫ", "。", "、", "…", "—", "¿", "«", "»"]
    seen = set(v)
    for w in WORDS + PIECES:
        if w not in seen:
            v.append(w)
            seen.add(w)
    return v


# ---- tokenizer ----------------------------------------------------------------------------
WHITE_SPACE = set(map(chr, [*range(0x09, 0x0E), 0x20, 0x85, 0xA0, 0x1680, *range(0x2000, 0x200B), 0x2028, 0x2029,
                            0x202F, 0x205F, 0x3000]))


def is_whitespace(c):
    return c in WHITE_SPACE


def is_control(c):
    if c in "\t\n\r":
        return False
    return unicodedata.category(c).startswith("C")


def is_punctuation(c):
    o = ord(c)
    if 33 <= o <= 47 or 58 <= o <= 64 or 91 <= o <= 96 or 123 <= o <= 126:
        return True
    return unicodedata.category(c).startswith("P")


def is_cjk(o):
    return any(a <= o <= b for a, b in ((0x4E00, 0x9FFF), (0x3400, 0x4DBF), (0x20000, 0x2A6DF), (0x2A700, 0x2B73F),
                                        (0x2B740, 0x2B81F), (0x2B820, 0x2CEAF), (0xF900, 0xFAFF), (0x2F800, 0x2FA1F)))


def normalize(text):
    out = []
    for c in text:
        if c == "\0" or c == "\ufffd" or is_control(c):
            continue
        if is_whitespace(c):
            out.append(" ")
        elif is_cjk(ord(c)):
            out += [" ", c, " "]
        else:
            out.append(c)
    text = unicodedata.normalize("NFD", "".join(out))
    text = "".join(c for c in text if unicodedata.category(c) != "Mn")
    return "".join(c.lower() for c in text)  # one character at a time: no final-sigma rule


def pre_tokenize(text):
    words, cur = [], ""
    for c in text:
        if is_whitespace(c):
            if cur:
                words.append(cur)
            cur = ""
        elif is_punctuation(c):
            if cur:
                words.append(cur)
            words.append(c)
            cur = ""
        else:
            cur += c
    if cur:
        words.append(cur)
    return words


def wordpiece(word, ids):
    if len(word) > 100:
        return [ids["[UNK]"]]
    out, start = [], 0
    while start < len(word):
        end, found = len(word), None
        while end > start:
            sub = ("##" if start > 0 else "") + word[start:end]
            if sub in ids:
                found = ids[sub]
                break
            end -= 1
        if found is None:
            return [ids["[UNK]"]]
        out.append(found)
        start = end
    return out


def load_vocab(path):
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return {line.rstrip(): i for i, line in enumerate(lines)}


def tokenize(text, ids, max_len):
    pieces = [i for w in pre_tokenize(normalize(text)) for i in wordpiece(w, ids)]
    return [ids["[CLS]"]] + pieces[: max_len - 2] + [ids["[SEP]"]]


# ---- model --------------------------------------------------------------------------------
class Layer(nn.Module):
    def __init__(self, d, h, ff):
        super().__init__()
        self.heads = h
        self.q_lin, self.k_lin, self.v_lin, self.out_lin = (nn.Linear(d, d) for _ in range(4))
        self.sa_layer_norm = nn.LayerNorm(d, eps=1e-12)
        self.lin1, self.lin2 = nn.Linear(d, ff), nn.Linear(ff, d)
        self.output_layer_norm = nn.LayerNorm(d, eps=1e-12)

    def forward(self, x):  # [L, D], every position real
        L, D = x.shape
        hd = D // self.heads
        split = lambda t: t.view(L, self.heads, hd).transpose(0, 1)  # [H, L, hd]
        q, k, v = split(self.q_lin(x)) / math.sqrt(hd), split(self.k_lin(x)), split(self.v_lin(x))
        ctx = torch.softmax(q @ k.transpose(1, 2), dim=-1) @ v
        sa = self.sa_layer_norm(self.out_lin(ctx.transpose(0, 1).reshape(L, D)) + x)
        ffn = self.lin2(nn.functional.gelu(self.lin1(sa)))
        return self.output_layer_norm(ffn + sa)


class DistilBert(nn.Module):
    def __init__(self, c, n_vocab):
        super().__init__()
        d = c["dim"]
        self.word_embeddings = nn.Embedding(n_vocab, d)
        self.position_embeddings = nn.Embedding(c["max_position_embeddings"], d)
        self.LayerNorm = nn.LayerNorm(d, eps=1e-12)
        self.layer = nn.ModuleList(Layer(d, c["n_heads"], c["hidden_dim"]) for _ in range(c["n_layers"]))

    def forward(self, ids):
        ids = torch.as_tensor(ids)
        x = self.LayerNorm(self.word_embeddings(ids) + self.position_embeddings(torch.arange(len(ids))))
        for layer in self.layer:
            x = layer(x)
        return x

    def hub_state_dict(self):
        """The parameters under DistilBertModel's names."""
        sd = collections.OrderedDict()
        for n, p in self.named_parameters():
            n = n.replace("layer.", "transformer.layer.", 1) if n.startswith("layer.") else "embeddings." + n
            for a in ("q_lin", "k_lin", "v_lin", "out_lin"):
                n = n.replace(f".{a}.", f".attention.{a}.")
            for a in ("lin1", "lin2"):
                n = n.replace(f".{a}.", f".ffn.{a}.")
            sd[n] = p.detach().float().clone()
        return sd

    def load_hub(self, sd):
        own = self.hub_state_dict()
        with torch.no_grad():
            for (n, p), hub in zip(self.named_parameters(), own):
                p.copy_(sd[hub].double())


def write_safetensors(path, tensors):
    header, offset, blobs = {}, 0, []
    for name, t in tensors.items():
        b = t.contiguous().numpy().astype("<f4").tobytes()
        header[name] = {"dtype": "F32", "shape": list(t.shape), "data_offsets": [offset, offset + len(b)]}
        offset += len(b)
        blobs.append(b)
    h = json.dumps(header).encode()
    h += b" " * ((8 - len(h) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)) + h + b"".join(blobs))


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8:8 + n])
    out = {}
    for name, m in header.items():
        if name == "__metadata__":
            continue
        a, b = m["data_offsets"]
        out[name] = torch.from_numpy(np.frombuffer(data[8 + n + a:8 + n + b], dtype="<f4").reshape(m["shape"]).copy())
    return out


def make(root, broken=None):
    torch.manual_seed(21)
    v = vocab()
    cfg = dict(CONFIG, vocab_size=len(v))
    model = DistilBert(cfg, len(v))
    with torch.no_grad():
        for p in model.parameters():
            p.normal_(0, 0.3)
    sd = model.hub_state_dict()
    for sub in ("safetensors", "bin"):
        os.makedirs(os.path.join(root, sub), exist_ok=True)
        with open(os.path.join(root, sub, "config.json"), "w") as f:
            json.dump(cfg, f, indent=2)
        with open(os.path.join(root, sub, "vocab.txt"), "w", encoding="utf-8") as f:
            f.write("\n".join(v) + "\n")
    st = os.path.join(root, "safetensors", "model.safetensors")
    write_safetensors(st, sd)
    masked = collections.OrderedDict(("distilbert." + k, t) for k, t in sd.items())
    masked["distilbert.embeddings.position_ids"] = torch.arange(cfg["max_position_embeddings"])[None]
    masked["vocab_transform.weight"] = torch.zeros(cfg["dim"], cfg["dim"])
    masked["vocab_projector.bias"] = torch.zeros(len(v))
    binf = os.path.join(root, "bin", "pytorch_model.bin")
    torch.save(masked, binf)
    d = os.path.join(root, "safetensors")
    if broken == "wrong-vocab":  # another model's vocabulary: fewer pieces than the config says
        with open(os.path.join(d, "vocab.txt"), "w", encoding="utf-8") as f:
            f.write("\n".join(v[:-7]) + "\n")
    elif broken == "no-unk":
        with open(os.path.join(d, "vocab.txt"), "w", encoding="utf-8") as f:
            f.write("\n".join(p for p in v if p != "[UNK]") + "\n[extra]\n")
    elif broken == "missing-key":
        write_safetensors(st, {k: t for k, t in sd.items() if k != "transformer.layer.1.ffn.lin2.weight"})
    elif broken == "wrong-shape":
        write_safetensors(st, {k: (t[:, :-1] if k == "transformer.layer.0.attention.k_lin.weight" else t)
                               for k, t in sd.items()})
    elif broken == "truncated":
        with open(st, "rb") as f:
            data = f.read()
        with open(st, "wb") as f:
            f.write(data[: len(data) // 2])
    elif broken in ("truncated-bin", "bin-not-zip"):
        os.remove(st)
        with open(binf, "rb") as f:
            data = f.read()
        with open(os.path.join(d, "pytorch_model.bin"), "wb") as f:
            f.write(data[: len(data) * 2 // 3] if broken == "truncated-bin" else b"\x80\x02not a zip")
    elif broken:
        raise SystemExit(f"unknown --break {broken}")
    print(root)


def main():
    a = sys.argv[1:]
    if len(a) >= 2 and a[0] == "make":
        make(a[1], a[3] if len(a) == 4 and a[2] == "--break" else None)
    elif len(a) == 3 and a[0] == "tokenize":
        ids = load_vocab(a[1])
        strings = json.load(open(a[2], encoding="utf-8"))
        json.dump([tokenize(s, ids, 10**9) for s in strings], sys.stdout)
    elif len(a) == 4 and a[0] == "forward":
        cfg = json.load(open(os.path.join(a[1], "config.json")))
        ids = load_vocab(os.path.join(a[1], "vocab.txt"))
        model = DistilBert(cfg, len(ids)).double()
        model.load_hub(read_safetensors(os.path.join(a[1], "model.safetensors")))
        strings = json.load(open(a[2], encoding="utf-8"))
        out = {"ids": [], "hidden": []}
        with torch.no_grad():
            for s in strings:
                t = tokenize(s, ids, cfg["max_position_embeddings"])
                out["ids"].append(t)
                out["hidden"].append(model(t).reshape(-1).tolist())
        json.dump(out, open(a[3], "w"))
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main()
