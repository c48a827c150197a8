#include "teach/infer/attention.h"

#include <algorithm>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "teach/infer/kernels.h"

namespace teach::infer {
namespace {

// Query rows per task: a [64, S] score block stays in L2 up to S of a few thousand.
constexpr int64_t kQueryBlock = 64;

int64_t key_panels(int64_t S) { return (S + kPanel - 1) / kPanel; }

int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

}  // namespace

AttentionScratch AttentionScratch::get(Workspace& ws, int64_t B, int64_t S, int64_t D, int64_t heads, int threads) {
  const int64_t hd = D / heads, panels = key_panels(S);
  return {ws.get(Slot::kpanels, size_t(B * heads * panels * hd * kPanel)),
          ws.get(Slot::scores, size_t(std::max(1, threads) * kQueryBlock * panels * kPanel))};
}

bool attention_wants_threads(int64_t B, int64_t S, int64_t D) { return B * S * S * D >= (int64_t(1) << 17); }

void self_attention(float* qkv, int64_t B, int64_t S, const int64_t* lengths, int64_t D, int64_t heads, float q_scale,
                    float* out, int64_t ldo, Workspace& ws, int threads) {
  const int nt = attention_wants_threads(B, S, D) ? std::max(1, threads) : 1;
  const auto scratch = AttentionScratch::get(ws, B, S, D, heads, nt);
  run_team(nt, [&] { self_attention_shared(qkv, B, S, lengths, D, heads, q_scale, out, ldo, scratch); });
}

void self_attention_shared(float* qkv, int64_t B, int64_t S, const int64_t* lengths, int64_t D, int64_t heads,
                           float q_scale, float* out, int64_t ldo, const AttentionScratch& scratch) {
  const int64_t hd = D / heads, ld = 3 * D;
  const int64_t kpanels = key_panels(S), panel_floats = hd * kPanel;
  const int64_t qblocks = (S + kQueryBlock - 1) / kQueryBlock, Spad = kpanels * kPanel;
  const KernelTable& kt = kernels();
  float* kp = scratch.kpanels;
  // q *= scale; k of each (sequence, head) packed as the B operand of q k^T (keys as columns).
#pragma omp for schedule(static)
  for (int64_t bh = 0; bh < B * heads; ++bh) {
    const int64_t b = bh / heads, h = bh % heads;
    for (int64_t s = 0; s < S; ++s) {
      float* q = qkv + (b * S + s) * ld + h * hd;
      for (int64_t c = 0; c < hd; ++c) q[c] *= q_scale;
    }
    float* dst = kp + bh * kpanels * panel_floats;
    for (int64_t p = 0; p < kpanels; ++p)
      for (int64_t j = 0; j < kPanel; ++j) {
        const int64_t s = p * kPanel + j;
        const float* k = s < S ? qkv + (b * S + s) * ld + D + h * hd : nullptr;
        for (int64_t c = 0; c < hd; ++c) dst[p * panel_floats + c * kPanel + j] = k ? k[c] : 0.0f;
      }
  }
#pragma omp for schedule(static)
  for (int64_t task = 0; task < B * heads * qblocks; ++task) {
    const int64_t bh = task / qblocks, b = bh / heads, h = bh % heads;
    const int64_t q0 = (task % qblocks) * kQueryBlock, nq = std::min(kQueryBlock, S - q0);
    const int64_t len = lengths ? lengths[b] : S;
    float* sc = scratch.scores + int64_t(thread_index()) * kQueryBlock * Spad;
    Gemm qk;
    qk.M = nq, qk.N = len, qk.K = hd;
    qk.A = qkv + (b * S + q0) * ld + h * hd, qk.lda = ld;
    qk.B = MatB{kp + bh * kpanels * panel_floats, kPanel, panel_floats, true};
    qk.C = sc, qk.ldc = Spad;
    kt.gemm_tiles(qk, 0, nq, 0, (len + kPanel - 1) / kPanel);
    for (int64_t r = 0; r < nq; ++r) kt.softmax(sc + r * Spad, len);
    Gemm pv;
    pv.M = nq, pv.N = hd, pv.K = len;
    pv.A = sc, pv.lda = Spad;
    pv.B = MatB{qkv + b * S * ld + 2 * D + h * hd, ld, kPanel, hd % kPanel == 0};
    pv.C = out + (b * S + q0) * ldo + h * hd, pv.ldc = ldo;
    kt.gemm_tiles(pv, 0, nq, 0, (hd + kPanel - 1) / kPanel);
  }
}

}  // namespace teach::infer
