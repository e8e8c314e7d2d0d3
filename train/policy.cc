#include "train/policy.h"

#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/torch.h>

#include "core/error.h"
#include "train/policy_internal.h"

namespace p4d {

void PolicyConfig::Check() const {
  CheckOption(!cameras.empty(), "PolicyConfig", "cameras", cameras.size(), "at least one observation camera");
  CheckOption(image_width >= 8 && image_width <= 1024, "PolicyConfig", "image_width", image_width, "must be in [8, 1024]");
  CheckOption(image_height >= 8 && image_height <= 1024, "PolicyConfig", "image_height", image_height,
              "must be in [8, 1024]");
  CheckOption(proprio_dim >= 0, "PolicyConfig", "proprio_dim", proprio_dim, "must be >= 0");
  CheckOption(action_dim >= 1, "PolicyConfig", "action_dim", action_dim, "must be >= 1");
  CheckOption(horizon >= 1 && horizon <= 1000, "PolicyConfig", "horizon", horizon, "must be in [1, 1000]");
  CheckOption(num_heads >= 1 && num_heads <= 64, "PolicyConfig", "num_heads", num_heads, "must be in [1, 64]");
  CheckOption(hidden_dim >= 8 && hidden_dim <= 4096 && hidden_dim % num_heads == 0, "PolicyConfig", "hidden_dim",
              hidden_dim, "must be in [8, 4096] and divisible by num_heads");
  CheckOption(num_layers >= 1 && num_layers <= 16, "PolicyConfig", "num_layers", num_layers, "must be in [1, 16]");
  CheckOption(point_dim == 2 || point_dim == 3, "PolicyConfig", "point_dim", point_dim, "must be 2 or 3");
  CheckOption(num_points >= 1 && num_points <= 100000, "PolicyConfig", "num_points", num_points,
              "must be in [1, 100000]");
}

namespace {
// Output size of a stride-2 convolution with kernel k and padding (k - 1) / 2.
int StridedSize(int size, int kernel) { return (size + 2 * ((kernel - 1) / 2) - kernel) / 2 + 1; }
}  // namespace

int PolicyConfig::feature_width() const {
  return StridedSize(StridedSize(StridedSize(StridedSize(image_width, 5), 3), 3), 3);
}
int PolicyConfig::feature_height() const {
  return StridedSize(StridedSize(StridedSize(StridedSize(image_height, 5), 3), 3), 3);
}

void to_json(nlohmann::json& json, const PolicyConfig& c) {
  json = {{"cameras", c.cameras},         {"image_width", c.image_width}, {"image_height", c.image_height},
          {"proprio_dim", c.proprio_dim}, {"action_dim", c.action_dim},   {"horizon", c.horizon},
          {"hidden_dim", c.hidden_dim},   {"num_layers", c.num_layers},   {"num_heads", c.num_heads},
          {"point_dim", c.point_dim},     {"point_head", c.point_head},   {"expert", c.expert},
          {"point_input", c.point_input}, {"num_points", c.num_points}, {"pool_horizon", c.pool_horizon}};
}

PolicyConfig PolicyConfigFromJson(const nlohmann::json& json, const std::string& where) {
  PolicyConfig c;
  auto get = [&](const char* field, auto* value) {
    if (!json.contains(field)) throw InputError(where, std::string("config.") + field, "a value", "none");
    try {
      json.at(field).get_to(*value);
    } catch (const nlohmann::json::exception&) {
      throw InputError(where, std::string("config.") + field, "a value of the right type", json.at(field).dump());
    }
  };
  get("cameras", &c.cameras);
  get("image_width", &c.image_width);
  get("image_height", &c.image_height);
  get("proprio_dim", &c.proprio_dim);
  get("action_dim", &c.action_dim);
  get("horizon", &c.horizon);
  get("hidden_dim", &c.hidden_dim);
  get("num_layers", &c.num_layers);
  get("num_heads", &c.num_heads);
  get("point_dim", &c.point_dim);
  get("point_head", &c.point_head);
  get("expert", &c.expert);
  get("point_input", &c.point_input);
  get("num_points", &c.num_points);
  get("pool_horizon", &c.pool_horizon);
  return c;
}

namespace {

using torch::jit::Module;

// TorchScript has no nn.functional here: linear layers are written as matmul + bias.
std::string Linear(const std::string& x, const std::string& name) {
  return "(torch.matmul(" + x + ", self." + name + "_w.t()) + self." + name + "_b)";
}

// The end of a pre-norm block over `x` (attention output in `a`): x += out(a); x += ff2(relu(ff1(ln2(x)))).
std::string ResidualTail(const std::string& x, int d) {
  return "    " + x + " = " + x + " + " + Linear("a", "out") + "\n    h = torch.layer_norm(" + x + ", [" +
         std::to_string(d) + "], self.ln2_w, self.ln2_b, 1e-5)\n    return " + x + " + " +
         Linear("torch.relu(" + Linear("h", "ff1") + ")", "ff2") + "\n";
}

// The camera names as the policy's error messages list them: [a, b].
std::string CameraList(const PolicyConfig& c) {
  std::string list = "[";
  for (size_t i = 0; i < c.cameras.size(); ++i) {
    if (i > 0) list += ", ";
    for (char ch : c.cameras[i]) list += (ch == '"' || ch == '\\' || ch == '\n') ? '?' : ch;  // a string literal
  }
  return list + "]";
}

class Builder {
 public:
  Builder() : unit_(std::make_shared<torch::jit::CompilationUnit>()) {}

  Module NewModule(const std::string& name) { return Module(c10::QualifiedName(name), unit_, /*shouldMangle=*/true); }

  static void AddLinear(Module* m, const std::string& name, int in, int out) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(in));
    m->register_parameter(name + "_w", (torch::rand({out, in}) * 2 - 1).mul_(bound).requires_grad_(), false);
    m->register_parameter(name + "_b", torch::zeros({out}).requires_grad_(), false);
  }
  static void AddConv(Module* m, const std::string& name, int in, int out, int kernel) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(in * kernel * kernel));
    m->register_parameter(name + "_w", (torch::rand({out, in, kernel, kernel}) * 2 - 1).mul_(bound).requires_grad_(),
                          false);
    m->register_parameter(name + "_b", torch::zeros({out}).requires_grad_(), false);
  }
  static void AddNorm(Module* m, const std::string& name, int dim) {
    m->register_parameter(name + "_w", torch::ones({dim}).requires_grad_(), false);
    m->register_parameter(name + "_b", torch::zeros({dim}).requires_grad_(), false);
  }
  static void AddEmbedding(Module* m, const std::string& name, std::vector<int64_t> shape) {
    m->register_parameter(name, (torch::randn(shape) * 0.02).requires_grad_(), false);
  }

  // Pre-norm self-attention block: forward(x [B,S,d]) -> [B,S,d].
  Module SelfAttentionBlock(const PolicyConfig& c) {
    Module m = NewModule("SelfAttentionBlock");
    const int d = c.hidden_dim;
    AddNorm(&m, "ln1", d);
    AddLinear(&m, "qkv", d, 3 * d);
    AddLinear(&m, "out", d, d);
    AddNorm(&m, "ln2", d);
    AddLinear(&m, "ff1", d, 2 * d);
    AddLinear(&m, "ff2", 2 * d, d);
    std::ostringstream s;
    s.precision(17);  // the attention scale as a double: the Python head computes it exactly
    const int heads = c.num_heads, head_dim = d / heads;
    s << "def forward(self, x):\n"
      << "    B = x.size(0)\n    S = x.size(1)\n"
      << "    h = torch.layer_norm(x, [" << d << "], self.ln1_w, self.ln1_b, 1e-5)\n"
      << "    qkv = " << Linear("h", "qkv") << ".view(B, S, 3, " << heads << ", " << head_dim
      << ").permute(2, 0, 3, 1, 4)\n"
      << "    a = torch.softmax(torch.matmul(qkv[0], qkv[1].transpose(-2, -1)) * " << 1.0 / std::sqrt(head_dim)
      << ", -1)\n"
      << "    a = torch.matmul(a, qkv[2]).transpose(1, 2).reshape(B, S, " << d << ")\n"
      << ResidualTail("x", d);
    m.define(s.str());
    return m;
  }

  // Pre-norm cross-attention block: forward(q [B,Q,d], context [B,S,d]) -> [B,Q,d].
  Module CrossAttentionBlock(const PolicyConfig& c) {
    Module m = NewModule("CrossAttentionBlock");
    const int d = c.hidden_dim;
    AddNorm(&m, "ln_q", d);
    AddNorm(&m, "ln_kv", d);
    AddLinear(&m, "q", d, d);
    AddLinear(&m, "kv", d, 2 * d);
    AddLinear(&m, "out", d, d);
    AddNorm(&m, "ln2", d);
    AddLinear(&m, "ff1", d, 2 * d);
    AddLinear(&m, "ff2", 2 * d, d);
    const int heads = c.num_heads, head_dim = d / heads;
    std::ostringstream s;
    s.precision(17);  // the attention scale as a double: the Python head computes it exactly
    s << "def forward(self, q, context):\n"
      << "    B = context.size(0)\n    S = context.size(1)\n    Q = q.size(1)\n"
      << "    hq = torch.layer_norm(q, [" << d << "], self.ln_q_w, self.ln_q_b, 1e-5)\n"
      << "    hc = torch.layer_norm(context, [" << d << "], self.ln_kv_w, self.ln_kv_b, 1e-5)\n"
      << "    qh = " << Linear("hq", "q") << ".view(B, Q, " << heads << ", " << head_dim << ").transpose(1, 2)\n"
      << "    kv = " << Linear("hc", "kv") << ".view(B, S, 2, " << heads << ", " << head_dim
      << ").permute(2, 0, 3, 1, 4)\n"
      << "    a = torch.softmax(torch.matmul(qh, kv[0].transpose(-2, -1)) * " << 1.0 / std::sqrt(head_dim)
      << ", -1)\n"
      << "    a = torch.matmul(a, kv[1]).transpose(1, 2).reshape(B, Q, " << d << ")\n"
      << ResidualTail("q", d);
    m.define(s.str());
    return m;
  }

  Module Backbone(const PolicyConfig& c) {
    Module m = NewModule("Backbone");
    const int d = c.hidden_dim, C = static_cast<int>(c.cameras.size()), H = c.horizon;
    const int cells = c.feature_width() * c.feature_height();
    AddConv(&m, "conv1", 3, 32, 5);
    AddConv(&m, "conv2", 32, 64, 3);
    AddConv(&m, "conv3", 64, 128, 3);
    AddConv(&m, "conv4", 128, d, 3);
    AddEmbedding(&m, "image_pos", {C * cells, d});
    if (c.proprio_dim > 0) AddLinear(&m, "proprio", c.proprio_dim, d);
    AddEmbedding(&m, "action_queries", {H, d});
    for (int l = 0; l < c.num_layers; ++l) m.register_module("block" + std::to_string(l), SelfAttentionBlock(c));
    AddNorm(&m, "final_ln", d);
    AddLinear(&m, "act1", d, d);
    AddLinear(&m, "act2", d, c.action_dim);
    m.register_buffer("proprio_mean", torch::zeros({c.proprio_dim}));
    m.register_buffer("proprio_std", torch::ones({c.proprio_dim}));
    m.register_buffer("action_mean", torch::zeros({c.action_dim}));
    m.register_buffer("action_std", torch::ones({c.action_dim}));
    std::ostringstream s;
    s << "def tokens(self, images, proprio):\n"
      << "    B = images.size(0)\n"
      << "    x = images.reshape(B * " << C << ", 3, " << c.image_height << ", " << c.image_width
      << ").float() * (1.0 / 255.0) - 0.5\n"
      << "    x = torch.relu(torch.conv2d(x, self.conv1_w, self.conv1_b, [2, 2], [2, 2]))\n"
      << "    x = torch.relu(torch.conv2d(x, self.conv2_w, self.conv2_b, [2, 2], [1, 1]))\n"
      << "    x = torch.relu(torch.conv2d(x, self.conv3_w, self.conv3_b, [2, 2], [1, 1]))\n"
      << "    x = torch.conv2d(x, self.conv4_w, self.conv4_b, [2, 2], [1, 1])\n"
      << "    x = x.reshape(B, " << C << ", " << d << ", " << cells << ").permute(0, 1, 3, 2).reshape(B, "
      << C * cells << ", " << d << ") + self.image_pos\n";
    if (c.proprio_dim > 0) {
      s << "    p = (proprio - self.proprio_mean) / self.proprio_std\n"
        << "    x = torch.cat([x, " << Linear("p", "proprio") << ".unsqueeze(1)], 1)\n";
    }
    s << "    x = torch.cat([x, self.action_queries.unsqueeze(0).expand(B, " << H << ", " << d << ")], 1)\n";
    for (int l = 0; l < c.num_layers; ++l) s << "    x = self.block" << l << ".forward(x)\n";
    s << "    return torch.layer_norm(x, [" << d << "], self.final_ln_w, self.final_ln_b, 1e-5)\n\n"
      << "def encode(self, images, proprio) -> Tuple[Tensor, Tensor]:\n"
      << "    x = self.tokens(images, proprio)\n"
      << "    n = x.size(1)\n"
      << "    return x[:, n - " << H << ":], x[:, :n - " << H << "]\n\n"
      << "def actions_normalized(self, z):\n"
      << "    return " << Linear("torch.relu(" + Linear("z", "act1") + ")", "act2") << "\n\n"
      << "def area_weights(self, n_in: int, n_out: int):\n"  // [n_out, n_in] overlaps, as cv::INTER_AREA's
      << "    scale = float(n_in) / float(n_out)\n"
      << "    lo = torch.arange(n_out).float().unsqueeze(1) * scale\n"
      << "    edge = torch.arange(n_in).float().unsqueeze(0)\n"
      << "    overlap = torch.min(lo + scale, edge + 1.0) - torch.max(lo, edge)\n"
      << "    return overlap.clamp(0.0, 1.0) / scale\n\n"
      << "def forward(self, images, proprio):\n"
      << "    assert images.dim() == 5 and images.size(1) == " << C << " and images.size(2) == 3, "
      << "\"policy.pt: images: expected uint8 [B, " << C << ", 3, h, w] (cameras " << CameraList(c)
      << " in this order), found {}\".format(images.size())\n"
      << "    assert proprio.dim() == 2 and proprio.size(0) == images.size(0) and proprio.size(1) == " << c.proprio_dim
      << ", \"policy.pt: proprio: expected float32 [B, " << c.proprio_dim << "], found {}\".format(proprio.size())\n"
      << "    if images.size(3) != " << c.image_height << " or images.size(4) != " << c.image_width << ":\n"
      << "        B = images.size(0)\n"
      << "        x = images.reshape(B * " << C << ", 3, images.size(3), images.size(4)).float()\n"
      << "        x = torch.matmul(torch.matmul(self.area_weights(images.size(3), " << c.image_height
      << "), x), self.area_weights(images.size(4), " << c.image_width << ").t())\n"
      << "        images = torch.floor(x + 0.5).clamp(0, 255).byte().reshape(B, " << C << ", 3, " << c.image_height
      << ", " << c.image_width << ")\n"
      << "    z, context = self.encode(images, proprio)\n"
      << "    return self.actions_normalized(z) * self.action_std + self.action_mean\n";
    m.define(s.str());
    return m;
  }

  Module PointHead(const PolicyConfig& c) {
    Module m = NewModule("PointHead");
    const int d = c.hidden_dim, D = c.point_dim, H = c.horizon;
    if (c.expert) {
      AddEmbedding(&m, "expert_queries", {H, d});
      m.register_module("expert", CrossAttentionBlock(c));
    }
    if (c.point_input) {
      AddLinear(&m, "pm1", D, d);
      AddLinear(&m, "pm2", d, d);
    } else {
      AddEmbedding(&m, "point_queries", {c.num_points, d});
    }
    // Fusion layer 1 over [z; e]: its weight split into the z half and the e half (one bias).
    const double bound = 1.0 / std::sqrt(2.0 * d);
    m.register_parameter("fz_w", (torch::rand({d, d}) * 2 - 1).mul_(bound).requires_grad_(), false);
    m.register_parameter("fe_w", (torch::rand({d, d}) * 2 - 1).mul_(bound).requires_grad_(), false);
    m.register_parameter("fz_b", torch::zeros({d}).requires_grad_(), false);
    AddLinear(&m, "f2", d, d);
    AddLinear(&m, "f3", d, D);
    m.register_buffer("point_mean", torch::zeros({D}));
    m.register_buffer("point_std", torch::ones({D}));
    std::ostringstream s;
    s << "def forward(self, points, z, context):\n";
    if (c.expert) {
      s << "    z = self.expert.forward(self.expert_queries.unsqueeze(0).expand(context.size(0), " << H << ", " << d
        << "), context)\n";
    }
    if (c.pool_horizon) s << "    z = z.mean(1, keepdim=True)\n";
    if (c.point_input) {
      s << "    p = (points - self.point_mean) / self.point_std\n"
        << "    e = " << Linear("torch.relu(" + Linear("p", "pm1") + ")", "pm2") << "\n";
    } else {
      s << "    e = self.point_queries.unsqueeze(0).expand(points.size(0), " << c.num_points << ", " << d << ")\n";
    }
    s << "    h = torch.relu(torch.matmul(z, self.fz_w.t()).unsqueeze(2) + torch.matmul(e, self.fe_w.t()).unsqueeze(1)"
      << " + self.fz_b)\n"
      << "    h = torch.relu(" << Linear("h", "f2") << ")\n"
      << "    return " << Linear("h", "f3") << "\n";
    m.define(s.str());
    return m;
  }

 private:
  std::shared_ptr<torch::jit::CompilationUnit> unit_;
};

}  // namespace

Policy BuildPolicy(const PolicyConfig& config, uint64_t seed) {
  config.Check();
  // The graph executor's profiling and re-optimisation make these small CPU graphs 2-3x slower per step
  // (measured: 65 vs 24 ms forward on the test architecture); plain interpretation it is.
  torch::jit::setGraphExecutorOptimize(false);
  torch::manual_seed(seed);
  Builder builder;
  Policy policy;
  policy.config = config;
  policy.backbone = builder.Backbone(config);
  policy.training = builder.NewModule("TrainingPolicy");
  policy.training.register_module("backbone", policy.backbone);
  if (config.point_head) {
    policy.point_head = builder.PointHead(config);
    policy.training.register_module("point_head", policy.point_head);
  }
  nlohmann::json json = config;
  policy.training.register_attribute("config_json", c10::StringType::get(), json.dump());
  // What the exported policy expects, readable without this code (docs/training.md).
  c10::List<std::string> cameras;
  for (const std::string& name : config.cameras) cameras.push_back(name);
  policy.backbone.register_attribute("cameras", c10::ListType::ofStrings(), cameras);
  policy.backbone.register_attribute("image_width", c10::IntType::get(), config.image_width);
  policy.backbone.register_attribute("image_height", c10::IntType::get(), config.image_height);
  policy.backbone.register_attribute("config_json", c10::StringType::get(), json.dump());
  return policy;
}

int64_t CountParameters(const torch::jit::Module& module) {
  int64_t count = 0;
  for (const at::Tensor& p : module.parameters(/*recurse=*/true)) count += p.numel();
  return count;
}

void CopyState(const torch::jit::Module& from, torch::jit::Module* to, const std::string& where) {
  std::map<std::string, at::Tensor> source;
  for (const auto& p : from.named_parameters(true)) source[p.name] = p.value;
  for (const auto& b : from.named_buffers(true)) source[b.name] = b.value;
  std::map<std::string, at::Tensor> target;
  for (const auto& p : to->named_parameters(true)) target[p.name] = p.value;
  for (const auto& b : to->named_buffers(true)) target[b.name] = b.value;
  for (const auto& [name, tensor] : target) {
    const auto it = source.find(name);
    if (it == source.end()) throw InputError(where, name, "a tensor of this architecture", "none");
    if (it->second.sizes() != tensor.sizes()) {
      std::ostringstream expected, found;
      expected << "shape " << tensor.sizes();
      found << "shape " << it->second.sizes();
      throw InputError(where, name, expected.str(), found.str());
    }
  }
  for (const auto& [name, tensor] : source) {
    if (target.count(name) == 0) throw InputError(where, name, "only tensors of this architecture", "an extra tensor");
  }
  torch::NoGradGuard no_grad;
  for (auto& [name, tensor] : target) tensor.copy_(source.at(name));
}

torch::jit::Module LoadCheckpointWeights(const std::string& path, Policy* policy) {
  torch::jit::Module saved;
  try {
    saved = torch::jit::load(path);
  } catch (const c10::Error& error) {
    throw InputError(path, "file", "a P4D policy checkpoint (TorchScript archive)", "an unreadable file");
  }
  if (!saved.hasattr("config_json")) throw InputError(path, "config_json", "a P4D policy checkpoint", "none");
  nlohmann::json stored;
  try {
    stored = nlohmann::json::parse(saved.attr("config_json").toStringRef());
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "config_json", "JSON", "unparsable text");
  }
  const nlohmann::json current = policy->config;
  for (const auto& [key, value] : current.items()) {
    if (!stored.contains(key)) throw InputError(path, "config." + key, value.dump(), "none");
    if (stored[key] != value) {
      throw InputError(path, "config." + key, value.dump() + " (this run's architecture)", stored[key].dump());
    }
  }
  CopyState(saved, &policy->training, path);
  return saved;
}

}  // namespace p4d
