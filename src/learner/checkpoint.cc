// The checkpoint format: PpoTrainer::Save and Load, the envelope with its checksum, the checks
// of a checkpoint's shape and values, and reading a trained network for evaluation.
#include <filesystem>
#include <sstream>

#include "hrc/base/byte_io.h"
#include "hrc/base/file_io.h"
#include "hrc/base/formats.h"
#include "hrc/env/observation.h"
#include "hrc/learner/ppo.h"
#include "trainer_impl.h"

namespace hrc {

using learner::NetworkShape;
using learner::ShapeOf;
using learner::SpecFor;

namespace {

// the envelope's tag and the versions (hrc/base/formats.h): 1, the learner's archive alone (read
// as the legacy layout in OpenCheckpoint); 2, inside an envelope with a checksum, plus run state
// (evaluates, never resumes: PpoTrainer::Load); 3, the flat Adam state and one sampling stream per
// environment
constexpr int64_t kCheckpointVersion = formats::kCheckpoint.version;
constexpr int64_t kEnvelopeTag = static_cast<int64_t>(formats::kCheckpoint.tag);

// the error for a checkpoint of a version this build does not read, naming the tag and versions
CheckpointError UnsupportedVersion(const std::string& path, int64_t version) {
  return CheckpointError(
      path + ": " + FormatRefusal(formats::kCheckpoint, formats::kCheckpoint.tag, version) +
      ", and version " + std::to_string(formats::kCheckpointUnenveloped) + " (no envelope)");
}

// a byte string as a uint8 tensor
torch::Tensor Bytes(const std::string& bytes) {
  return torch::from_blob(const_cast<char*>(bytes.data()), {int64_t(bytes.size())}, torch::kUInt8)
      .clone();
}

// a uint8 tensor of a checkpoint back into a byte string
std::string FromBytes(const std::string& path, const std::string& what, torch::Tensor t) {
  if (t.scalar_type() != torch::kUInt8 || t.dim() != 1) {
    throw CheckpointError(path + ": " + what + " is not a byte string");
  }
  t = t.contiguous();
  return std::string(reinterpret_cast<const char*>(t.data_ptr<uint8_t>()), t.numel());
}

// data-parallel checkpoints: what each rank adds, its environments' part in global order
struct EnvPart {
  std::vector<int64_t> rng_words, starts;
  std::vector<std::string> states;
};

std::string ToBytes(const EnvPart& p) {
  ByteWriter w;
  w.PutVector(p.rng_words);
  w.PutVector(p.starts);
  w.Put<uint64_t>(p.states.size());
  for (const std::string& e : p.states) w.PutVector(std::vector<char>(e.begin(), e.end()));
  return w.bytes();
}

void Append(const std::string& bytes, EnvPart* p) {
  ByteReader in(bytes, "a rank's checkpoint part");
  for (int64_t v : in.GetVector<int64_t>()) p->rng_words.push_back(v);
  for (int64_t v : in.GetVector<int64_t>()) p->starts.push_back(v);
  const uint64_t n = in.Get<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    std::vector<char> e = in.GetVector<char>();
    p->states.emplace_back(e.begin(), e.end());
  }
  if (!in.done()) in.Fail();
}

}  // namespace

void PpoTrainer::Save(const std::string& path, const BatchEnv* env,
                      const std::string& run_state) const {
  const Impl& m = *impl_;
  auto words = [](const Rng& r) {
    std::array<uint64_t, 4> s = r.state();
    return std::vector<int64_t>(s.begin(), s.end());
  };
  EnvPart part;
  for (const Rng& r : m.env_rngs) {
    for (int64_t w : words(r)) part.rng_words.push_back(w);
  }
  part.starts.assign(m.last_episode_starts.begin(), m.last_episode_starts.end());
  if (env) part.states = env->SaveState();
  if (m.group) {
    // every rank's environments, in rank (= global) order; rank 0 alone writes
    const std::vector<std::string> parts = m.group->Gather(ToBytes(part));
    if (m.group->rank() != 0) return;
    part = EnvPart();
    for (const std::string& p : parts) Append(p, &part);
  }
  torch::serialize::OutputArchive a;
  a.write("meta", torch::tensor({kCheckpointVersion, int64_t(m.spec.input_dim),
                                 int64_t(m.n_actions), int64_t(m.cfg.hidden)}));
  a.write("obs_layout", Bytes(m.obs_layout));
  a.write("cell", Bytes(m.cell_name + "\n" + m.cell_digest));
  a.write("net_depth", torch::tensor({int64_t(m.cfg.depth)}));
  a.write("net_activation", Bytes(ActivationName(m.cfg.activation)));
  a.write("critic_input", Bytes(CriticInputName(m.cfg.critic_input)));
  torch::serialize::OutputArchive model;
  m.net->save(model);
  a.write("model", model);
  a.write("adam_m", m.adam_m);
  a.write("adam_v", m.adam_v);
  a.write("adam_step", torch::tensor({m.adam_step}));
  a.write("rng", torch::tensor(words(m.rng)));
  const std::vector<int64_t>& env_words = part.rng_words;
  a.write("env_rngs", torch::tensor(env_words.empty() ? std::vector<int64_t>{} : env_words));
  a.write("progress", torch::tensor({int64_t(m.timesteps), int64_t(m.updates)}));
  const std::vector<int64_t>& starts = part.starts;
  a.write("last_episode_starts", torch::tensor(starts.empty() ? std::vector<int64_t>{} : starts));
  const std::vector<std::string>& env_state = part.states;
  a.write("env_count", torch::tensor({int64_t(env_state.size())}));
  for (size_t i = 0; i < env_state.size(); ++i) {
    // the environment's snapshot as raw bytes
    a.write("env_state_" + std::to_string(i), Bytes(env_state[i]));
  }
  a.write("run_state", Bytes(run_state));
  // the envelope: the archive above as one byte string and its checksum
  std::ostringstream inner;
  a.save_to(inner);
  const std::string payload = inner.str();
  torch::serialize::OutputArchive envelope;
  envelope.write("format", torch::tensor({kEnvelopeTag, kCheckpointVersion}));
  envelope.write("payload", Bytes(payload));
  envelope.write("checksum", torch::tensor({static_cast<int64_t>(Fnv1a64(payload))}));
  std::ostringstream file;
  envelope.save_to(file);
  WriteFileAtomic(path, file.str());
}

namespace {

// An opened checkpoint: the archive that holds the learner, and the bytes it was read from.
struct OpenedCheckpoint {
  torch::serialize::InputArchive archive;
  std::shared_ptr<const std::string> bytes;  // the archive's serialized form
  bool legacy = false;                       // version 1: no checksum, no run state
  int64_t version = 1;
};

std::string ReadCheckpointFile(const std::string& path) {
  try {
    return ReadFile(path, "checkpoint");
  } catch (const IoError& e) {
    throw CheckpointError(e.what());
  }
}

// checks the envelope's checksum of checkpoint `file` (read from `path`) and opens the archive
// inside
OpenedCheckpoint OpenCheckpoint(const std::string& path, std::string file) {
  OpenedCheckpoint out;
  try {
    torch::serialize::InputArchive envelope;
    envelope.load_from(file.data(), file.size());
    torch::Tensor format, payload, checksum;
    if (!envelope.try_read("format", format)) {
      // the legacy layout (formats.h): version 1 wrote the learner's archive directly, without an
      // envelope
      out.archive.load_from(file.data(), file.size());
      out.bytes = std::make_shared<const std::string>(std::move(file));
      out.legacy = true;
      return out;
    }
    if (format.numel() != 2 || format[0].item<int64_t>() != kEnvelopeTag) {
      throw CheckpointError(path + ": not a HRC Twin checkpoint (unknown envelope)");
    }
    out.version = format[1].item<int64_t>();
    if (out.version < formats::kCheckpoint.oldest || out.version > kCheckpointVersion) {
      throw UnsupportedVersion(path, out.version);
    }
    if (!envelope.try_read("payload", payload) || !envelope.try_read("checksum", checksum) ||
        payload.scalar_type() != torch::kUInt8 || checksum.numel() != 1) {
      throw CheckpointError(path + ": checkpoint is incomplete (no payload or checksum)");
    }
    payload = payload.contiguous();
    auto data = std::make_shared<std::string>(reinterpret_cast<const char*>(payload.data_ptr()),
                                              payload.numel());
    const uint64_t stored = static_cast<uint64_t>(checksum[0].item<int64_t>());
    const uint64_t computed = Fnv1a64(*data);
    if (stored != computed) {
      throw CheckpointError(path + ": checksum mismatch (stored " + HexDigest(stored) +
                            ", computed " + HexDigest(computed) + "): the file is damaged");
    }
    out.archive.load_from(data->data(), data->size());
    out.bytes = std::move(data);
  } catch (const c10::Error&) {
    throw CheckpointError(path + ": not a HRC Twin checkpoint (corrupt or wrong format)");
  }
  return out;
}

// checks the metadata and the observation layout, and, with `want`, the network's shape; returns
// the network's shape the checkpoint was trained with (before depth, activation and critic input
// were recorded, every network had 2 tanh layers and a critic reading the observation)
NetworkShape CheckShape(const std::string& path, torch::serialize::InputArchive& a, int obs_dim,
                        int n_actions, const NetworkShape* want, const std::string& obs_layout,
                        const std::string& cell_name, const std::string& cell_digest) {
  torch::Tensor meta;
  if (!a.try_read("meta", meta) || meta.scalar_type() != torch::kLong || meta.dim() != 1) {
    throw CheckpointError(path + ": not a HRC Twin checkpoint (no metadata)");
  }
  auto v = meta.accessor<int64_t, 1>();
  if (meta.numel() != 4) throw CheckpointError(path + ": not a HRC Twin checkpoint (bad metadata)");
  if (v[0] < formats::kCheckpointUnenveloped || v[0] > kCheckpointVersion) {
    throw UnsupportedVersion(path, v[0]);
  }
  // the cell: checkpoints from before cell descriptions were trained on the palletizing cell
  torch::Tensor cell_bytes;
  std::string trained_cell = "palletizing", trained_digest;
  if (a.try_read("cell", cell_bytes)) {
    const std::string c = FromBytes(path, "cell", cell_bytes);
    const size_t nl = c.find('\n');
    trained_cell = c.substr(0, nl);
    trained_digest = nl == std::string::npos ? "" : c.substr(nl + 1);
  }
  if (trained_cell != cell_name ||
      (!trained_digest.empty() && !cell_digest.empty() && trained_digest != cell_digest)) {
    throw CheckpointError(path + ": trained on cell '" + trained_cell + "' (description " +
                          (trained_digest.empty() ? "before digests" : trained_digest) +
                          "), this run's cell is '" + cell_name + "' (description " + cell_digest +
                          "); set env.cell to the description it was trained on");
  }
  // checkpoints from before perception modes were trained on the oracle layout
  torch::Tensor layout_bytes;
  const std::string layout = a.try_read("obs_layout", layout_bytes)
                                 ? FromBytes(path, "observation layout", layout_bytes)
                                 : std::string("oracle");
  if (layout != obs_layout) {
    throw CheckpointError(path + ": trained on observation layout '" + layout + "' (" +
                          std::to_string(v[1]) + " floats), this run uses '" + obs_layout + "' (" +
                          std::to_string(obs_dim) + " floats); set " +
                          ObservationLayoutSettings(layout) + " to run it");
  }
  if (v[3] < 1 || v[3] > 65536) {
    throw CheckpointError(path + ": checkpoint has hidden width " + std::to_string(v[3]));
  }
  NetworkShape shape;
  shape.hidden = static_cast<int>(v[3]);
  torch::Tensor depth, activation, critic;
  if (a.try_read("net_depth", depth)) {
    if (depth.numel() != 1 || depth.scalar_type() != torch::kLong || depth.item<int64_t>() < 1 ||
        depth.item<int64_t>() > 64) {
      throw CheckpointError(path + ": checkpoint has no valid network depth");
    }
    shape.depth = static_cast<int>(depth.item<int64_t>());
  }
  if (a.try_read("net_activation", activation)) {
    const std::string name = FromBytes(path, "network activation", activation);
    if (!ActivationFromName(name, &shape.activation)) {
      throw CheckpointError(path + ": checkpoint has an unknown activation '" + name + "'");
    }
  }
  if (a.try_read("critic_input", critic)) {
    const std::string name = FromBytes(path, "critic input", critic);
    if (!CriticInputFromName(name, &shape.critic_input)) {
      throw CheckpointError(path + ": checkpoint has an unknown critic input '" + name + "'");
    }
  }
  const int input_dim = learner::InputDim(obs_dim, shape);
  if (v[1] != input_dim || v[2] != n_actions || (want && v[3] != want->hidden)) {
    throw CheckpointError(path + ": checkpoint has obs_dim " + std::to_string(v[1]) +
                          ", n_actions " + std::to_string(v[2]) + ", hidden " +
                          std::to_string(v[3]) + "; expected obs_dim " + std::to_string(input_dim) +
                          ", n_actions " + std::to_string(n_actions) +
                          (want ? ", hidden " + std::to_string(want->hidden) : ""));
  }
  if (want && (shape.depth != want->depth || shape.activation != want->activation)) {
    throw CheckpointError(path + ": checkpoint has " + std::to_string(shape.depth) + " " +
                          ActivationName(shape.activation) + " layers per head; expected " +
                          std::to_string(want->depth) + " " + ActivationName(want->activation));
  }
  if (want && shape.critic_input != want->critic_input) {
    throw CheckpointError(path + ": checkpoint's critic reads '" +
                          CriticInputName(shape.critic_input) + "'; expected '" +
                          CriticInputName(want->critic_input) + "' (learner.critic_input)");
  }
  return shape;
}

// refuses a network holding NaN or Inf: it would act on garbage
void CheckFinite(const std::string& path, const learner::ActorCritic& net) {
  for (const auto& p : net->named_parameters()) {
    if (!torch::isfinite(p.value()).all().item<bool>()) {
      throw CheckpointError(path + ": parameter '" + p.key() +
                            "' holds NaN or Inf values; the checkpoint is refused");
    }
  }
}

OpenedCheckpoint OpenCheckpoint(const std::string& path) {
  return OpenCheckpoint(path, ReadCheckpointFile(path));
}

// data-parallel: keeps this rank's slice [first, first + n) of the global `items`; throws
// CheckpointError naming `path` if they are not `world` slices of n
template <typename T>
void KeepSlice(const std::string& path, const char* what, int first, int n, int world,
               std::vector<T>* items) {
  if (items->size() != size_t(n) * world) {
    throw CheckpointError(path + ": holds " + std::to_string(items->size()) + " " + what +
                          " but this run has " + std::to_string(world) + " ranks x " +
                          std::to_string(n) + " environments");
  }
  *items = std::vector<T>(items->begin() + first, items->begin() + first + n);
}

}  // namespace

std::string PpoTrainer::Load(const std::string& path, BatchEnv* env) {
  Impl& m = *impl_;
  // data-parallel: rank 0 reads the file and sends it to the others
  OpenedCheckpoint opened =
      m.group
          ? OpenCheckpoint(path, FromRankZero(*m.group, [&] { return ReadCheckpointFile(path); }))
          : OpenCheckpoint(path);
  torch::serialize::InputArchive& a = opened.archive;
  const NetworkShape want = ShapeOf(m.cfg);
  CheckShape(path, a, m.obs_dim, m.n_actions, &want, m.obs_layout, m.cell_name, m.cell_digest);
  if (opened.legacy && env) {
    throw CheckpointError(path +
                          ": written by an older version (no checksum, no environment "
                          "snapshots); it can be evaluated but not resumed");
  }
  if (opened.version < kCheckpointVersion && env) {
    throw CheckpointError(path + ": written by checkpoint version " +
                          std::to_string(opened.version) +
                          " (another optimizer layout); it can be evaluated but not resumed");
  }
  std::string run_state;
  try {
    torch::serialize::InputArchive model;
    a.read("model", model);
    m.net->load(model);
    CheckFinite(path, m.net);
    m.Flatten();  // loading replaced the parameters' storage
    if (opened.version >= 3) {
      torch::Tensor adam_m, adam_v, adam_step, env_rngs;
      a.read("adam_m", adam_m);
      a.read("adam_v", adam_v);
      a.read("adam_step", adam_step);
      a.read("env_rngs", env_rngs);
      if (adam_m.sizes() != m.flat.sizes() || adam_v.sizes() != m.flat.sizes() ||
          env_rngs.numel() % 4 != 0) {
        throw CheckpointError(path + ": optimizer state of another shape");
      }
      m.adam_m = adam_m.clone();
      m.adam_v = adam_v.clone();
      m.adam_step = adam_step[0].item<int64_t>();
      m.env_rngs.clear();
      for (int64_t k = 0; k < env_rngs.numel(); k += 4) {
        std::array<uint64_t, 4> s;
        for (int j = 0; j < 4; ++j) s[j] = static_cast<uint64_t>(env_rngs[k + j].item<int64_t>());
        m.env_rngs.emplace_back();
        m.env_rngs.back().set_state(s);
      }
    }
    torch::Tensor rng, progress, starts, count, run;
    a.read("rng", rng);
    a.read("progress", progress);
    a.read("last_episode_starts", starts);
    a.read("env_count", count);
    std::array<uint64_t, 4> s;
    for (int i = 0; i < 4; ++i) s[i] = static_cast<uint64_t>(rng[i].item<int64_t>());
    m.rng.set_state(s);
    m.timesteps = progress[0].item<int64_t>();
    m.updates = static_cast<int>(progress[1].item<int64_t>());
    m.last_episode_starts.clear();
    for (int64_t i = 0; i < starts.numel(); ++i) {
      m.last_episode_starts.push_back(static_cast<uint8_t>(starts[i].item<int64_t>()));
    }
    if (!opened.legacy) {
      a.read("run_state", run);
      run_state = FromBytes(path, "run state", run);
    }
    if (env) {
      const int64_t n = count[0].item<int64_t>();
      if (n == 0) {
        throw CheckpointError(path +
                              ": holds no environment state; it can be evaluated but not "
                              "resumed");
      }
      std::vector<std::string> env_state(n);
      for (size_t i = 0; i < env_state.size(); ++i) {
        torch::Tensor e;
        a.read("env_state_" + std::to_string(i), e);
        env_state[i] = FromBytes(path, "environment state " + std::to_string(i), e);
      }
      if (m.group) {
        const int N = env->num_envs(), W = m.world();
        KeepSlice(path, "environments", m.first_env, N, W, &env_state);
        KeepSlice(path, "sampling streams", m.first_env, N, W, &m.env_rngs);
        KeepSlice(path, "episode flags", m.first_env, N, W, &m.last_episode_starts);
      }
      env->LoadState(env_state);
    }
  } catch (const c10::Error& e) {
    throw CheckpointError(path + ": checkpoint is incomplete or corrupt");
  } catch (const std::invalid_argument& e) {
    throw CheckpointError(path + ": " + e.what());
  }
  return run_state;
}

std::string ReadCheckpointRunState(const std::string& path) {
  OpenedCheckpoint opened = OpenCheckpoint(path);
  if (opened.legacy) {
    throw CheckpointError(path +
                          ": written by an older version (no checksum, no environment "
                          "snapshots); it can be evaluated but not resumed");
  }
  torch::Tensor run;
  try {
    opened.archive.read("run_state", run);
  } catch (const c10::Error&) {
    throw CheckpointError(path + ": checkpoint is incomplete or corrupt");
  }
  return FromBytes(path, "run state", run);
}

std::string CheckpointPath(const std::string& path) {
  if (KindOfPath(path) == PathKind::kFolder) return (std::filesystem::path(path) / "checkpoint.pt");
  return path;
}

namespace learner {

TrainedNetwork ReadTrainedNetwork(const std::string& file, PerceptionMode mode, LeaveModel leave,
                                  const Cell& cell) {
  OpenedCheckpoint opened = OpenCheckpoint(file);
  const int obs_dim = ObsDim(cell, mode);
  const int actions = cell.num_actions();
  const NetworkShape shape =
      CheckShape(file, opened.archive, obs_dim, actions, nullptr,
                 ObservationLayoutName(mode, leave), cell.name(), cell.digest());
  TrainedNetwork out{SpecFor(obs_dim, actions, shape), {}};
  try {
    torch::set_num_threads(1);
    ActorCritic net(out.spec);
    torch::serialize::InputArchive model;
    opened.archive.read("model", model);
    net->load(model);
    CheckFinite(file, net);
    for (const torch::Tensor& p : net->parameters()) {
      torch::Tensor f = p.detach().flatten().contiguous();
      out.params.insert(out.params.end(), f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
    }
  } catch (const c10::Error&) {
    throw CheckpointError(file + ": checkpoint model does not load");
  }
  return out;
}

}  // namespace learner
}  // namespace hrc
