#include "teach_train/train/trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>
#include <sstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/core/progress.h"
#include "teach/data/dataset_motion.h"
#include "teach/data/vocabulary.h"
#include "teach/features/normalization.h"
#include "teach/features/rfeats.h"
#include "teach/text/paraphrases.h"
#include "teach/text/vocabulary.h"
#include "teach_train/model/model_io.h"
#include "teach_train/train/checkpoint_header.h"
#include "teach_train/train/device.h"

namespace teach::train {
namespace {

uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t h = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull + (a << 6) + (a >> 2));
  return h ^ (h >> 31);
}

// Opens a checkpoint or model archive and checks its format tag and version; `what` names
// the kind of file in the one-line errors.
torch::serialize::InputArchive open_archive(const std::filesystem::path& path, const char* format,
                                            const std::string& what, c10::Device device) {
  check_input_file(path, InputKind::checkpoint);
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path.string(), device);  // tensors saved on another device come to this one
  } catch (const c10::Error&) {
    throw Error(what + " " + path.string() + ": not readable (corrupted, truncated or not a teach " + what + ")");
  }
  ArchiveHeader h;
  c10::IValue v;
  if (ar.try_read("format", v) && v.isString()) h.format = v.toStringRef();
  if (ar.try_read("version", v) && v.isInt()) h.version = v.toInt();
  check_archive_header(h, format, what, path.string());
  return ar;
}

// Normalized features (frames x 135, double) as a float32 [T, 135] tensor.
at::Tensor feature_tensor(std::vector<double> f, const features::Normalizer& norm) {
  norm.normalize(f);
  const int64_t T = int64_t(f.size() / features::kFeatureDim);
  return torch::from_blob(f.data(), {T, features::kFeatureDim}, torch::kFloat64).to(torch::kFloat32);
}

// Token features of a batch of texts, [B, L, dim] zero-padded with L = max(1, longest), and
// the [B, L] mask of the real tokens.
std::pair<at::Tensor, at::Tensor> text_batch(text::TextEncoder& enc, const std::vector<std::string>& texts) {
  std::vector<std::shared_ptr<const text::TextFeatures>> f;
  int64_t L = 1;
  for (const auto& t : texts) {
    f.push_back(enc.encode(t));
    L = std::max(L, f.back()->length);
  }
  const int64_t B = int64_t(texts.size()), D = enc.dim();
  auto feats = torch::zeros({B, L, D});
  auto mask = torch::zeros({B, L}, torch::kBool);
  for (int64_t b = 0; b < B; ++b) {
    const int64_t n = f[b]->length;
    if (n == 0) continue;
    feats[b].narrow(0, 0, n).copy_(torch::from_blob(const_cast<float*>(f[b]->tokens.data()), {n, D}, torch::kFloat32));
    mask[b].narrow(0, 0, n).fill_(true);
  }
  return {feats, mask};
}

at::Tensor pad_stack(const std::vector<at::Tensor>& xs) {
  int64_t T = 0;
  for (const auto& x : xs) T = std::max(T, x.size(0));
  std::vector<at::Tensor> out;
  for (const auto& x : xs) out.push_back(torch::constant_pad_nd(x, {0, 0, 0, T - x.size(0)}));
  return torch::stack(out);
}

// Standard-normal noise, each row from its own CPU generator seeded by (seed, step, the
// sample's place in the whole batch, which draw of the step): the same however the batch is
// split over ranks and whatever the device.
model::NoiseFn sample_noise(uint64_t seed, int64_t step, int64_t first, c10::Device device) {
  auto draw = std::make_shared<uint64_t>(0);
  return [=](int64_t B, int64_t D) {
    std::vector<at::Tensor> rows;
    for (int64_t b = 0; b < B; ++b) {
      auto gen = at::make_generator<at::CPUGeneratorImpl>(
          mix(mix(seed ^ 0x5EEDull, uint64_t(step)), uint64_t(first + b) * 16 + *draw));
      rows.push_back(torch::randn({D}, gen));
    }
    ++*draw;
    return torch::stack(rows).to(device);
  };
}

model::PairBatch to_device(model::PairBatch b, c10::Device device) {
  for (at::Tensor* t :
       {&b.text_0, &b.mask_0, &b.text_1, &b.mask_1, &b.motion_0, &b.motion_1, &b.turn_1, &b.feat_mean, &b.feat_std})
    if (t->defined()) *t = t->to(device);
  return b;
}

}  // namespace

features::Normalizer training_normalizer(const data::Dataset& ds, const TrainConfig& cfg) {
  // The dataset's statistics are of the released frame; another frame has its own.
  if (cfg.facing == Facing::heading && cfg.action_frame == ActionFrame::shared)
    return features::Normalizer(ds.mean, ds.std);
  return data::pair_statistics(ds, cfg.facing, cfg.action_frame);
}

std::vector<Sample> make_samples(const data::Dataset& ds, const TrainConfig& cfg, bool val) {
  std::vector<Sample> out;
  const auto& method = cfg.model.traits();
  if (!method.trains_on_pairs) {
    for (const auto& s : ds.segments) {
      if (ds.clips[s.clip].val != val || s.end - s.begin < 16) continue;
      Sample smp;
      smp.text_0 = s.text, smp.clip = s.clip, smp.begin = s.begin, smp.end = s.end;
      out.push_back(std::move(smp));
    }
    return out;
  }
  const int64_t P = cfg.model.hist_frames;
  for (size_t i = 0; i < ds.pairs.size(); ++i) {
    const auto& p = ds.pairs[i];
    if (ds.clips[p.clip].val != val) continue;
    if (method.past_conditioned && p.t_begin - p.a_begin <= P) continue;
    Sample s;
    s.pair = int64_t(i), s.clip = p.clip, s.begin = p.a_begin, s.end = p.b_end;
    s.text_0 = p.text_a, s.text_1 = p.text_b;  // Joint joins them per draw (sample_texts)
    out.push_back(std::move(s));
  }
  return out;
}

SampleFeatures pair_sample_features(const data::Dataset& ds, const Sample& s, const TrainConfig& cfg,
                                    const features::Normalizer& norm) {
  if (s.pair < 0 || s.pair >= int64_t(ds.pairs.size())) throw Error("train: the sample is not a pair of the dataset");
  auto f = data::pair_features(ds, ds.pairs[size_t(s.pair)], cfg.facing, cfg.action_frame);
  return {feature_tensor(std::move(f.feats), norm), f.turn_1};
}

Trainer::Trainer(TrainConfig cfg, const data::Dataset& ds, std::shared_ptr<text::TextEncoder> text,
                 std::filesystem::path out_dir, ProcessGroup* group)
    : cfg_(std::move(cfg)),
      ds_(ds),
      text_(std::move(text)),
      out_(std::move(out_dir)),
      norm_(training_normalizer(ds, cfg_)),
      fps_(ds.fps),
      group_(group),
      device_(resolve_device(cfg_.device, cfg_.precision, group ? group->local_rank() : 0)),
      rank_(group ? group->rank() : 0),
      world_(group ? group->size() : 1),
      prefetch_([this](int64_t step) { return rank_batch(step); }) {
  if (cfg_.batch_size % world_ != 0)
    throw Error("train: batch_size " + std::to_string(cfg_.batch_size) + " does not split evenly over " +
                std::to_string(world_) + " ranks");
  if (text_->dim() != cfg_.model.text_dim)
    throw Error("train: the text encoder gives " + std::to_string(text_->dim()) +
                "-d token features but model.text_dim is " + std::to_string(cfg_.model.text_dim));
  train_ = make_samples(ds, cfg_, false);
  val_ = make_samples(ds, cfg_, true);
  vocabulary_ = data::training_vocabulary(ds);
  if (cfg_.model.traits().trains_on_pairs) {
    bool weighted = false;
    double sum = 0;
    for (const auto& smp : train_) {
      const double w = ds.pairs[size_t(smp.pair)].weight;
      weighted = weighted || w != 1.0;
      cum_weight_.push_back(sum += w);
    }
    if (!weighted)
      cum_weight_.clear();  // uniform: the seeded permutation per epoch, as before
    else if (!(sum > 0))
      throw Error("train: every training pair has weight 0");
  }
  paraphrases_ = data::dataset_paraphrases(ds, "train: the dataset");
  if (cfg_.paraphrase_share > 0 && paraphrases_.empty())
    throw Error("train: paraphrase_share is set but the dataset has no paraphrases (teach prepare --paraphrases)");
  // A paraphrase is known to the model as well as its label (teach explain).
  if (cfg_.paraphrase_share > 0) {
    const auto base = vocabulary_;
    for (const auto& e : base)
      if (const auto it = paraphrases_.find(e.text); it != paraphrases_.end())
        for (const auto& p : it->second)
          if (std::none_of(vocabulary_.begin(), vocabulary_.end(), [&](const auto& v) { return v.text == p; }))
            vocabulary_.push_back({p, e.pairs, e.seconds, e.text});
  }
  if (train_.empty())
    throw Error("train: the dataset has no training samples for method '" + std::string(cfg_.model.traits().name) +
                "'");
  torch::manual_seed(cfg_.seed);
  model_ = model::TeachModel(cfg_.model);
  model_->to(device_);
  if (group_) {
    auto state = model_->parameters();
    for (const auto& b : model_->buffers()) state.push_back(b);
    group_->broadcast(state);
    buckets_ = std::make_unique<GradientBuckets>(*group_, model_->parameters());
  }
  opt_ = std::make_unique<torch::optim::AdamW>(model_->parameters(),
                                               torch::optim::AdamWOptions(cfg_.lr).weight_decay(cfg_.weight_decay));
  if (cfg_.ema_decay > 0)
    for (const auto& p : model_->parameters()) ema_.push_back(p.detach().clone());
}

void Trainer::update_ema(int64_t step) {
  if (ema_.empty()) return;
  // The warm-up keeps the first steps' average from leaning on the initial weights.
  const double d = std::min(cfg_.ema_decay, double(1 + step) / double(10 + step));
  torch::NoGradGuard guard;
  const auto params = model_->parameters();
  for (size_t i = 0; i < params.size(); ++i) ema_[i].mul_(d).add_(params[i].detach(), 1.0 - d);
}

void Trainer::with_ema_weights(const std::function<void()>& f) {
  if (ema_.empty()) return f();
  torch::NoGradGuard guard;
  auto params = model_->parameters();
  std::vector<at::Tensor> saved;
  for (size_t i = 0; i < params.size(); ++i) {
    saved.push_back(params[i].detach().clone());
    params[i].copy_(ema_[i]);
  }
  struct Restore {
    std::vector<at::Tensor>& params;
    const std::vector<at::Tensor>& saved;
    ~Restore() {
      torch::NoGradGuard guard;
      for (size_t i = 0; i < params.size(); ++i) params[i].copy_(saved[i]);
    }
  } restore{params, saved};
  f();
}

std::vector<size_t> Trainer::batch_indices(int64_t step) const {
  const int64_t n = int64_t(train_.size());
  if (!cum_weight_.empty()) {
    // Weighted draws (the dataset's pair weights), with replacement, seeded by (seed, step).
    std::mt19937_64 rng(mix(cfg_.seed ^ 0xD4A3ull, uint64_t(step)));
    std::vector<size_t> idx;
    for (int64_t i = 0; i < cfg_.batch_size; ++i) {
      const double u = double(rng() >> 11) * 0x1.0p-53 * cum_weight_.back();
      idx.push_back(size_t(std::upper_bound(cum_weight_.begin(), cum_weight_.end(), u) - cum_weight_.begin()));
      idx.back() = std::min(idx.back(), size_t(n - 1));
    }
    return idx;
  }
  const int64_t per_epoch = std::max<int64_t>(1, n / cfg_.batch_size);
  const int64_t epoch = step / per_epoch, k = step % per_epoch;
  std::vector<size_t> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937_64 rng(mix(cfg_.seed, uint64_t(epoch)));
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<size_t> idx;
  for (int64_t i = 0; i < cfg_.batch_size; ++i) idx.push_back(perm[size_t((k * cfg_.batch_size + i) % n)]);
  return idx;
}

model::PairBatch Trainer::rank_batch(int64_t step) {
  const auto idx = batch_indices(step);
  const int64_t per = cfg_.batch_size / world_, first = rank_ * per;
  const std::vector<size_t> mine(idx.begin() + first, idx.begin() + first + per);
  return to_device(make_batch(mine, train_, mix(cfg_.seed ^ 0xC0FFEE, uint64_t(step)), first), device_);
}

std::pair<std::string, std::string> Trainer::sample_texts(const Sample& s, uint64_t crop_seed, int64_t place,
                                                          bool augment) const {
  // Joint reads both actions as one text, each possibly paraphrased.
  auto joined = [this](std::pair<std::string, std::string> t) {
    if (cfg_.model.traits().one_pass) return std::pair<std::string, std::string>{t.first + ", " + t.second, ""};
    return t;
  };
  // Training draws may take a paraphrase of a text (TrainConfig::paraphrase_share); never validation.
  if (!augment || cfg_.paraphrase_share <= 0) return joined({s.text_0, s.text_1});
  std::mt19937_64 words(mix(crop_seed ^ 0x9A7A9ull, uint64_t(place)));
  auto say = [&](const std::string& t) -> std::string {
    const double u = double(words() >> 11) * 0x1.0p-53;
    const auto it = paraphrases_.find(t);
    if (it == paraphrases_.end() || u >= cfg_.paraphrase_share) return t;
    return it->second[size_t(words() % it->second.size())];
  };
  auto a = say(s.text_0);
  return joined({std::move(a), s.text_1.empty() ? std::string() : say(s.text_1)});
}

std::vector<std::string> Trainer::batch_texts(int64_t step) const {
  std::vector<std::string> out;
  const auto idx = batch_indices(step);
  const uint64_t crop_seed = mix(cfg_.seed ^ 0xC0FFEE, uint64_t(step));
  for (size_t k = 0; k < idx.size(); ++k) {
    auto [a, b] = sample_texts(train_[idx[k]], crop_seed, int64_t(k), true);
    out.push_back(std::move(a));
    if (two_actions()) out.push_back(std::move(b));
  }
  return out;
}

model::PairBatch Trainer::make_batch(const std::vector<size_t>& idx, const std::vector<Sample>& pool,
                                     uint64_t crop_seed, int64_t first) {
  std::vector<std::string> t0, t1;
  std::vector<at::Tensor> m0, m1;
  std::vector<double> turns;
  model::PairBatch b;
  const bool augment = &pool == &train_;
  for (size_t k = 0; k < idx.size(); ++k) {
    const auto& s = pool[idx[k]];
    std::mt19937_64 rng(mix(crop_seed, uint64_t(first) + k));
    const auto said = sample_texts(s, crop_seed, first + int64_t(k), augment);
    t0.push_back(said.first);
    at::Tensor x, x1;
    if (!cfg_.model.traits().trains_on_pairs) {
      // A random crop of at most max_frames, featurized (and canonicalized) on its own.
      int64_t b0 = 0, n = s.end - s.begin;
      if (n > cfg_.max_frames) {
        std::uniform_int_distribution<int64_t> start(0, n - cfg_.max_frames);
        b0 = start(rng), n = cfg_.max_frames;
      }
      const auto crop = data::clip_motion(ds_, s.clip, s.begin + b0, s.begin + b0 + n);
      x = feature_tensor(features::motion_to_features(crop, cfg_.facing, n), norm_);
    } else {
      auto sf = pair_sample_features(ds_, s, cfg_, norm_);
      x = std::move(sf.feats);
      turns.push_back(sf.turn_1);
      if (two_actions()) {
        const auto& p = ds_.pairs[size_t(s.pair)];
        const int64_t len0 = p.t_begin - p.a_begin;
        x1 = x.narrow(0, len0, x.size(0) - len0);
        x = x.narrow(0, 0, len0);
      }
    }
    m0.push_back(x);
    b.len_0.push_back(x.size(0));
    if (two_actions()) {
      t1.push_back(said.second);
      m1.push_back(x1);
      b.len_1.push_back(x1.size(0));
    }
  }
  std::tie(b.text_0, b.mask_0) = text_batch(*text_, t0);
  b.motion_0 = pad_stack(m0);
  if (two_actions()) {
    std::tie(b.text_1, b.mask_1) = text_batch(*text_, t1);
    b.motion_1 = pad_stack(m1);
    if (cfg_.action_frame == ActionFrame::travel) {
      b.turn_1 = torch::tensor(turns, torch::kFloat64).to(torch::kFloat32);
      std::tie(b.feat_mean, b.feat_std) = model::normalization_tensors(norm_, torch::kFloat32);
    }
  }
  return b;
}

StepLog Trainer::train_step(int64_t step) {
  model_->train();
  const auto batch = prefetch_.get(step, step + 1 < cfg_.steps);
  std::map<std::string, at::Tensor> losses;
  {
    PrecisionScope precision(device_, cfg_.precision);
    losses = model::training_losses(
        model_, batch, sample_noise(cfg_.seed, step, rank_ * (cfg_.batch_size / world_), device_), loss_weights());
  }
  opt_->zero_grad();
  losses["total"].backward();
  if (buckets_) buckets_->finish();
  const double lr = cfg_.lr_at(step);
  for (auto& g : opt_->param_groups()) g.options().set_lr(lr);
  opt_->step();
  update_ema(step);
  std::vector<double> values;
  for (const auto& [k, v] : losses) values.push_back(v.item<double>());
  if (group_) {
    // The whole batch's losses: the mean of the ranks' means over equal slices.
    auto t = torch::tensor(values, torch::kFloat64).to(device_);
    group_->allreduce_sum(t);
    t = t.cpu() / double(world_);
    values.assign(t.data_ptr<double>(), t.data_ptr<double>() + t.numel());
  }
  StepLog log{step, {}};
  size_t i = 0;
  for (const auto& [k, v] : losses) log.losses[k] = values[i++];
  log.lr = lr;
  return log;
}

std::map<std::string, double> Trainer::validate() {
  std::map<std::string, double> sum;
  if (val_.empty()) return sum;
  with_ema_weights([&] { sum = validate_current(); });
  return sum;
}

std::map<std::string, double> Trainer::validate_current() {
  std::map<std::string, double> sum;
  prefetch_.idle();  // the text encoder is needed here
  torch::NoGradGuard guard;
  PrecisionScope precision(device_, cfg_.precision);
  model_->eval();
  // A fixed noise stream so validation losses are comparable across steps.
  auto gen = at::make_generator<at::CPUGeneratorImpl>(cfg_.seed + 12345);
  model::NoiseFn noise = [&](int64_t B, int64_t D) { return torch::randn({B, D}, gen).to(device_); };
  int64_t n = 0;
  for (int64_t k = 0; k < cfg_.val_batches; ++k) {
    std::vector<size_t> idx;
    for (int64_t i = 0; i < cfg_.batch_size && size_t(k * cfg_.batch_size + i) < val_.size(); ++i)
      idx.push_back(size_t(k * cfg_.batch_size + i));
    if (idx.empty()) break;
    const auto batch = to_device(make_batch(idx, val_, uint64_t(k), 0), device_);
    model::BranchOutputs branches;
    auto losses = model::training_losses(model_, batch, noise, loss_weights(), &branches);
    for (const auto& [name, v] : losses) sum["val_" + name] += v.item<double>();
    // How much each branch's decoded motion moves, as a fraction of its target's movement, and
    // the mean standard deviation of its latent (near 1, the prior's: the sample is mostly noise).
    for (const auto& [name, q] : branches.encoded) sum["val_sigma_" + name] += q.sigma().mean().item<double>();
    const std::vector<int64_t>* lens[2] = {&batch.len_0, &batch.len_1};
    at::Tensor target[2] = {model::masked_joint_amplitude(batch.motion_0, batch.len_0), {}};
    if (batch.motion_1.defined()) target[1] = model::masked_joint_amplitude(batch.motion_1, batch.len_1);
    for (const auto& [name, x] : branches.decoded) {
      const int action = name.back() - '0';  // "text_1", "motion_0", ...
      sum["val_amplitude_" + name] += (model::masked_joint_amplitude(x, *lens[action]) / target[action]).item<double>();
    }
    ++n;
  }
  for (auto& [k, v] : sum) v /= double(n);
  return sum;
}

void Trainer::save_checkpoint(const std::filesystem::path& path) const {
  // Every rank's generator states, [ranks, bytes] (collective: every rank calls this).
  auto gather = [&](const at::Tensor& state) {
    if (!group_) return state.unsqueeze(0);
    return torch::stack(group_->allgather(state.to(device_))).cpu();
  };
  const auto rng = gather(at::detail::getDefaultCPUGenerator().get_state());
  const auto rng_cuda =
      device_.is_cuda() ? gather(at::globalContext().defaultGenerator(device_).get_state()) : at::Tensor();
  if (!writer()) return;
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string(kCheckpointFormat)));
  ar.write("version", c10::IValue(kCheckpointVersion));
  ar.write("config", c10::IValue(cfg_.to_json().dump()));
  ar.write("step", c10::IValue(step_));
  ar.write("rng", rng);
  if (rng_cuda.defined()) ar.write("rng_cuda", rng_cuda);
  torch::serialize::OutputArchive m, o;
  model_->save(m);
  opt_->save(o);
  ar.write("model", m);
  ar.write("optimizer", o);
  if (!ema_.empty()) {
    torch::serialize::OutputArchive e;
    for (size_t i = 0; i < ema_.size(); ++i) e.write(std::to_string(i), ema_[i]);
    ar.write("ema", e);
  }
  write_file_atomic_via(path, [&](const std::filesystem::path& tmp) { ar.save_to(tmp.string()); });
}

void Trainer::load_checkpoint(const std::filesystem::path& path) {
  auto ar = open_archive(path, kCheckpointFormat, "checkpoint", device_);
  c10::IValue v;
  std::optional<std::string> config;
  if (ar.try_read("config", v) && v.isString()) config = v.toStringRef();
  const auto saved = checkpoint_config(config, path.string());
  auto cmp_now = cfg_.to_json(), cmp_saved = saved.to_json();
  // A resumed run may train longer, and on another device or precision; not under a cosine
  // schedule, whose rate at each step depends on the length of the run.
  if (cfg_.lr_schedule == LrSchedule::cosine && saved.lr_schedule == LrSchedule::cosine && saved.steps != cfg_.steps)
    throw Error("checkpoint " + path.string() + ": lr_schedule cosine decays over its " + std::to_string(saved.steps) +
                " steps, so it resumes only with steps=" + std::to_string(saved.steps));
  for (const char* key : {"steps", "device", "precision"}) cmp_now.erase(key), cmp_saved.erase(key);
  if (cmp_now != cmp_saved)
    throw Error("checkpoint " + path.string() + ": its config differs from this run's (" + cmp_saved.dump() + ")");
  try {
    ar.read("step", v);
    step_ = v.toInt();
    at::Tensor rng, rng_cuda;
    ar.read("rng", rng);
    if (rng.dim() == 1) rng = rng.unsqueeze(0);  // written by one rank before ranks existed
    const bool has_cuda = ar.try_read("rng_cuda", rng_cuda);
    torch::serialize::InputArchive m, o;
    ar.read("model", m);
    ar.read("optimizer", o);
    model_->load(m);
    opt_->load(o);
    if (!ema_.empty()) {
      // The configs match, so a run with an average wrote one.
      torch::serialize::InputArchive e;
      ar.read("ema", e);
      for (size_t i = 0; i < ema_.size(); ++i) {
        at::Tensor t;
        e.read(std::to_string(i), t);
        if (!t.sizes().equals(ema_[i].sizes()))
          throw Error("checkpoint " + path.string() + ": its moving average does not match this model");
        ema_[i].copy_(t);
      }
    }
    const int64_t saved_world = rng.size(0);
    if (saved_world != world_ && writer())
      std::cerr << "train: warning: the checkpoint was written by " << saved_world << " ranks and this run has "
                << world_ << ": the batches are the same, the dropout masks are not those of an uninterrupted run\n";
    torch::manual_seed(rank_seed());
    if (rank_ < saved_world) {
      at::Generator cpu = at::detail::getDefaultCPUGenerator();  // a handle on the global one
      cpu.set_state(rng[rank_].cpu());
      if (device_.is_cuda() && has_cuda && rng_cuda.size(0) == saved_world) {
        at::Generator cuda = at::globalContext().defaultGenerator(device_);
        cuda.set_state(rng_cuda[rank_].cpu());
      }
    }
  } catch (const c10::Error&) {
    throw Error("checkpoint " + path.string() + ": its tensors do not match this model");
  }
}

uint64_t Trainer::rank_seed() const { return rank_ == 0 ? cfg_.seed : mix(cfg_.seed, uint64_t(rank_)); }

void Trainer::run(bool resume, bool progress) {
  progress = progress && writer();
  if (writer()) std::filesystem::create_directories(out_);
  const auto ckpt = out_ / "checkpoint.pt";
  const auto log_path = out_ / "metrics.jsonl";
  if (resume) {
    // Every rank reads it (several machines: OUT on a shared file system).
    if (!std::filesystem::exists(ckpt)) throw Error("train: --resume but " + ckpt.string() + " does not exist");
    load_checkpoint(ckpt);
  }
  if (writer() && resume) {
    // Drop log lines written after the checkpoint: the resumed run writes them again.
    std::istringstream in(std::filesystem::exists(log_path) ? read_input(log_path, InputKind::run_log) : "");
    std::string keep, line;
    while (std::getline(in, line)) {
      auto j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_discarded() && j.value("step", int64_t(0)) < step_) keep += line + "\n";
    }
    write_file_atomic(log_path, keep);
  } else if (writer()) {
    write_file_atomic(log_path, "");
  }
  if (!resume) torch::manual_seed(rank_seed());
  // Announced once the inputs (the checkpoint included) have been read, so a bad one is the
  // only line a failed start prints.
  if (progress) {
    int64_t params = 0;
    for (const auto& p : model_->parameters()) params += p.numel();
    std::cerr << "train: " << cfg_.model.traits().name << ", " << params << " parameters, " << cfg_.steps
              << " steps on " << device_.str() << (world_ > 1 ? " x " + std::to_string(world_) + " ranks" : "") << "\n";
  }
  std::ofstream log;
  if (writer()) log.open(log_path, std::ios::app);
  std::unique_ptr<Progress> bar;
  if (progress) bar = std::make_unique<Progress>("train " + std::string(cfg_.model.traits().name), cfg_.steps);
  auto t0 = std::chrono::steady_clock::now();
  while (step_ < cfg_.steps) {
    auto s = train_step(step_);
    if (!std::isfinite(s.losses["total"]))
      throw Error("train: the loss became non-finite at step " + std::to_string(step_));
    if (step_ % cfg_.log_every == 0 && writer()) {
      nlohmann::json j = {{"step", step_}};
      for (const auto& [k, v] : s.losses) j[k] = v;
      j["lr"] = s.lr;
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      j["seconds"] = secs;
      log << j.dump() << "\n" << std::flush;
    }
    ++step_;
    if (step_ % cfg_.val_every == 0 && writer()) {
      auto v = validate();
      if (!v.empty()) {
        nlohmann::json j = {{"step", step_ - 1}};
        for (const auto& [k, x] : v) j[k] = x;
        log << j.dump() << "\n" << std::flush;
      }
    }
    if (step_ % cfg_.checkpoint_every == 0 || step_ == cfg_.steps) save_checkpoint(ckpt);
    if (bar) {
      char note[64];
      std::snprintf(note, sizeof note, "loss %.4f", s.losses["total"]);
      bar->update(step_, note);
    }
  }
  if (bar) bar->finish();
  if (!writer()) return;
  // Generation needs the statistics the features were normalized with.
  formats::ModelMeta meta;
  meta.config = cfg_.model;
  meta.feat_mean = norm_.mean();
  meta.feat_std = norm_.std();
  meta.fps = fps_;
  meta.action_frame = cfg_.action_frame;
  meta.text_encoder = text_->id();
  meta.train = {{"config", cfg_.to_json()}, {"step", step_}};
  meta.vocabulary = text::embed_vocabulary(vocabulary_, *text_);
  with_ema_weights([&] { model::save_model_file(out_ / "model.safetensors", model_, meta); });
}

}  // namespace teach::train
