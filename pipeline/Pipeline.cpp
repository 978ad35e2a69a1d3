#include "pipeline/Pipeline.hpp"

#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <set>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Yaml.hpp"
#include "pipeline/Registry.hpp"

namespace rangenav {

std::string stageLabel(const StageSpec& s) { return "stage '" + s.tag + "' (" + s.type + ")"; }

namespace {

bool validTag(const std::string& t) {
  if (t.empty()) return false;
  for (const char c : t)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

void flatten(const YAML::Node& n, std::vector<std::string>& out, const std::string& place, const std::string& what) {
  for (const auto& item : n) {
    if (item.IsSequence()) flatten(item, out, place, what);
    else if (item.IsScalar()) out.push_back(item.Scalar());
    else throw ConfigError(place + ": " + what + ": expected a value or a list of values");
  }
}

RawParam rawParam(const std::string& key, const YAML::Node& v, const std::string& place, const std::string& label) {
  RawParam r;
  r.key = key;
  r.place = place;
  if (v.IsScalar()) {
    r.scalar = v.Scalar();
  } else if (v.IsSequence()) {
    r.is_list = true;
    flatten(v, r.items, place, label + ": key '" + key + "'");
  } else if (v.IsNull()) {
    r.scalar = "";
  } else {
    throw ConfigError(place + ": " + label + ": key '" + key + "': expected a value or a list of values, got a map");
  }
  return r;
}

/// Finds a cycle among the `left` stages (each has an input in `left`); returns the tags on it.
std::string describeCycle(const Pipeline& p, const std::vector<bool>& left, std::size_t start) {
  std::vector<std::size_t> path;
  std::map<std::size_t, std::size_t> seen;
  std::size_t v = start;
  while (!seen.count(v)) {
    seen[v] = path.size();
    path.push_back(v);
    for (const auto u : p.inputs[v])
      if (left[u]) { v = u; break; }
  }
  std::string s;
  for (std::size_t k = seen[v]; k < path.size(); ++k) s += "'" + p.stages[path[k]].tag + "' <- ";
  return s + "'" + p.stages[v].tag + "'";
}

void applySet(Pipeline& p, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) throw ConfigError("--set '" + assignment + "': expected TAG.PARAM=VALUE");
  const std::string lhs = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  const auto dot = lhs.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == lhs.size())
    throw ConfigError("--set '" + assignment + "': expected TAG.PARAM=VALUE");
  const std::string tag = lhs.substr(0, dot), key = lhs.substr(dot + 1);
  StageSpec* s = nullptr;
  for (auto& st : p.stages)
    if (st.tag == tag) s = &st;
  if (!s) {
    std::string tags;
    for (const auto& st : p.stages) tags += (tags.empty() ? "" : ", ") + st.tag;
    throw ConfigError(p.file + ": --set " + lhs + ": no stage tagged '" + tag + "' (tags: " + tags + ")");
  }
  const YAML::Node v = loadYamlString(value, "--set " + lhs);
  RawParam r = rawParam(key, v ? v : YAML::Node(""), "--set " + lhs, stageLabel(*s));
  auto it = std::find_if(s->params.begin(), s->params.end(), [&](const RawParam& x) { return x.key == key; });
  if (it != s->params.end()) *it = std::move(r);
  else s->params.push_back(std::move(r));
}

}  // namespace

Pipeline parsePipeline(const std::string& text, const std::string& file, const std::vector<std::string>& sets) {
  Pipeline p;
  p.file = file;
  const YAML::Node root = loadYamlString(text, file);
  if (!root || !root.IsSequence() || root.size() == 0)
    throw ConfigError(yamlPlace(file, root) + ": a pipeline is a non-empty YAML list of stages ({type, tag?, inputs?, params?})");

  // Stages, tags, parameters as written.
  std::map<std::string, int> type_count;
  std::vector<bool> tag_given;
  for (const auto& node : root) {
    const std::string place = yamlPlace(file, node);
    if (!node.IsMap()) throw ConfigError(place + ": a stage is a map {type, tag?, inputs?, params?}");
    StageSpec s;
    s.place = place;
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (key != "type" && key != "tag" && key != "inputs" && key != "params")
        throw ConfigError(yamlPlace(file, kv.first) + ": stage: unknown key '" + key + "' (known: type, tag, inputs, params)");
    }
    if (!node["type"] || !node["type"].IsScalar()) throw ConfigError(place + ": stage: key 'type': missing (a stage type such as filters.median)");
    s.type = node["type"].Scalar();
    if (!isStageType(s.type)) {
      try {
        createStage(s.type);
      } catch (const ConfigError& e) {
        throw ConfigError(yamlPlace(file, node["type"]) + ": key 'type': " + e.what());
      }
    }
    const int n = ++type_count[s.type];
    s.tag = n == 1 ? s.type : s.type + "_" + std::to_string(n);
    bool given = false;
    if (node["tag"]) {
      const YAML::Node t = node["tag"];
      if (!t.IsScalar() || !validTag(t.Scalar()))
        throw ConfigError(yamlPlace(file, t) + ": stage (" + s.type + "): key 'tag': expected letters, digits, '_' or '-'");
      s.tag = t.Scalar();
      given = true;
    }
    tag_given.push_back(given);
    if (node["inputs"]) {
      const YAML::Node in = node["inputs"];
      s.inputs_place = yamlPlace(file, in);
      if (in.IsScalar()) s.inputs.push_back(in.Scalar());
      else if (in.IsSequence()) {
        for (const auto& t : in) {
          if (!t.IsScalar()) throw ConfigError(s.inputs_place + ": " + stageLabel(s) + ": key 'inputs': expected a tag or a list of tags");
          s.inputs.push_back(t.Scalar());
        }
      } else throw ConfigError(s.inputs_place + ": " + stageLabel(s) + ": key 'inputs': expected a tag or a list of tags");
    }
    if (node["params"]) {
      const YAML::Node ps = node["params"];
      if (ps.IsMap()) {
        for (const auto& kv : ps)
          s.params.push_back(rawParam(kv.first.as<std::string>(), kv.second, yamlPlace(file, kv.first), stageLabel(s)));
      } else if (!ps.IsNull()) {
        throw ConfigError(yamlPlace(file, ps) + ": " + stageLabel(s) + ": key 'params': expected a map of parameters");
      }
    }
    p.stages.push_back(std::move(s));
  }

  // Duplicate tags (explicit tags may not collide with each other or with default tags).
  std::map<std::string, std::size_t> by_tag;
  for (std::size_t i = 0; i < p.stages.size(); ++i) {
    const auto [it, fresh] = by_tag.emplace(p.stages[i].tag, i);
    if (!fresh)
      throw ConfigError(p.stages[i].place + ": " + stageLabel(p.stages[i]) + ": key 'tag': duplicate tag '" +
                        p.stages[i].tag + "' (first used at " + p.stages[it->second].place + ")");
  }

  // Inputs: named tags, else the previous stage; readers take none.
  p.inputs.resize(p.stages.size());
  for (std::size_t i = 0; i < p.stages.size(); ++i) {
    StageSpec& s = p.stages[i];
    const StageInfo info = createStage(s.type)->info();
    if (!s.inputs.empty()) {
      for (const auto& t : s.inputs) {
        const auto it = by_tag.find(t);
        if (it == by_tag.end())
          throw ConfigError(s.inputs_place + ": " + stageLabel(s) + ": key 'inputs': no stage tagged '" + t + "'");
        if (it->second == i) throw ConfigError(s.inputs_place + ": " + stageLabel(s) + ": key 'inputs': a stage cannot read its own output");
        p.inputs[i].push_back(it->second);
      }
    } else if (info.min_inputs > 0) {
      if (i == 0)
        throw ConfigError(s.place + ": " + stageLabel(s) + ": key 'inputs': the first stage must be a reader (or name its inputs)");
      p.inputs[i].push_back(i - 1);
    }
    const int n = static_cast<int>(p.inputs[i].size());
    if (n < info.min_inputs || n > info.max_inputs) {
      const std::string where = s.inputs_place.empty() ? s.place : s.inputs_place;
      throw ConfigError(where + ": " + stageLabel(s) + ": key 'inputs': takes " +
                        (info.max_inputs == 0 ? std::string("no inputs (it is a reader)")
                                              : std::to_string(info.min_inputs) + ".." + std::to_string(info.max_inputs) + " inputs") +
                        ", got " + std::to_string(n));
    }
  }

  // Topological order (Kahn; ties broken by file order).
  std::vector<bool> left(p.stages.size(), true);
  for (std::size_t done = 0; done < p.stages.size(); ++done) {
    std::size_t pick = p.stages.size();
    for (std::size_t i = 0; i < p.stages.size() && pick == p.stages.size(); ++i) {
      if (!left[i]) continue;
      bool ready = true;
      for (const auto u : p.inputs[i]) ready = ready && !left[u];
      if (ready) pick = i;
    }
    if (pick == p.stages.size()) {
      std::size_t first = 0;
      while (!left[first]) ++first;
      const StageSpec& s = p.stages[first];
      throw ConfigError((s.inputs_place.empty() ? s.place : s.inputs_place) + ": " + stageLabel(s) +
                        ": key 'inputs': cycle " + describeCycle(p, left, first));
    }
    left[pick] = false;
    p.order.push_back(pick);
  }

  for (const auto& a : sets) applySet(p, a);
  return p;
}

Pipeline loadPipeline(const std::string& path, const std::vector<std::string>& sets) {
  std::string text;
  try {
    text = readFile(path);
  } catch (const InputError& e) {
    throw ConfigError(std::string("pipeline: ") + e.what());
  }
  return parsePipeline(text, path, sets);
}

namespace {

struct Instance {
  std::unique_ptr<Stage> stage;
  std::unique_ptr<ParamSet> params;
};

std::vector<Instance> instantiate(const Pipeline& p, const RunOptions& o, bool input_may_come_later) {
  std::vector<Instance> out;
  bool first_reader = true;
  for (const auto& s : p.stages) {
    Instance in;
    in.stage = createStage(s.type);
    in.stage->setTag(s.tag);
    in.params = std::make_unique<ParamSet>(stageLabel(s), s.place);
    in.stage->declare(*in.params);
    in.params->parse(s.params);
    if (std::string* fn = in.stage->inputFilename()) {
      if (first_reader && !o.input.empty()) *fn = o.input;
      if (fn->empty() && !(first_reader && input_may_come_later))
        throw ConfigError(in.params->error("filename", first_reader ? "no file to read (set it, or give INPUT on the command line)"
                                                                    : "no file to read"));
      first_reader = false;
    }
    in.stage->configure(*in.params);
    out.push_back(std::move(in));
  }
  return out;
}

std::string stemOf(const std::string& path) {
  std::string base = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
  const auto dot = base.find_last_of('.');
  if (dot != std::string::npos && dot > 0) base = base.substr(0, dot);
  return base;
}

std::string firstInput(std::vector<Instance>& inst) {
  for (auto& i : inst)
    if (std::string* fn = i.stage->inputFilename()) return *fn;
  return "";
}

void checkOutputs(const Pipeline& p, std::vector<Instance>& inst, const StageContext& ctx) {
  std::map<std::string, std::size_t> targets;
  for (std::size_t i = 0; i < inst.size(); ++i) {
    const std::string pattern = inst[i].stage->outputPattern();
    if (pattern.empty()) continue;
    const std::string t = ctx.resolveOutput(pattern);
    const auto [it, fresh] = targets.emplace(t, i);
    if (!fresh)
      throw ConfigError(inst[i].params->error("filename", "writes '" + t + "', as " + stageLabel(p.stages[it->second]) + " does"));
  }
}

[[noreturn]] void rethrowPrefixed(const std::string& prefix) {
  try {
    throw;
  } catch (const ConfigError& e) {
    throw ConfigError(prefix + e.what());
  } catch (const FormatError& e) {
    throw FormatError(prefix + e.what());
  } catch (const DegenerateError& e) {
    throw DegenerateError(prefix + e.what());
  } catch (const InputError& e) {
    throw InputError(prefix + e.what());
  } catch (const IoError& e) {
    throw IoError(prefix + e.what());
  } catch (const Error& e) {
    throw Error(prefix + e.what());
  } catch (const std::bad_alloc&) {
    throw Error(prefix + "out of memory");
  } catch (const std::exception& e) {
    throw Error(prefix + "unexpected error: " + e.what());
  } catch (...) {
    throw Error(prefix + "unexpected error");
  }
}

void makeDirs(const std::string& dir) {
  if (dir.empty() || dir == ".") return;
  std::string cur;
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = dir.find('/', pos + 1);
    cur = dir.substr(0, pos);
    if (cur.empty()) continue;
    if (::mkdir(cur.c_str(), 0777) != 0 && errno != EEXIST)
      throw IoError(dir + ": cannot create the output directory: " + std::strerror(errno));
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) throw IoError(dir + ": not a directory");
}

}  // namespace

void validatePipeline(const Pipeline& p, const RunOptions& o) {
  std::vector<Instance> inst = instantiate(p, o, true);
  StagedOutputs none;
  StageContext ctx(o.out_dir, stemOf(firstInput(inst)), p.file, none);
  checkOutputs(p, inst, ctx);
}

RunResult runPipeline(const Pipeline& p, const RunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Instance> inst = instantiate(p, o, false);
  RunResult result;
  result.input = firstInput(inst);
  StagedOutputs staged;
  StageContext ctx(o.out_dir, stemOf(result.input), p.file, staged);
  ctx.input = result.input;
  checkOutputs(p, inst, ctx);
  makeDirs(o.out_dir);

  std::vector<DataPtr> data(p.stages.size());
  std::vector<std::size_t> consumers(p.stages.size(), 0);
  for (const auto& in : p.inputs)
    for (const auto u : in) ++consumers[u];
  for (const auto i : p.order) {
    const std::string prefix = p.file + ": " + stageLabel(p.stages[i]) + ": ";
    std::vector<DataPtr> inputs;
    for (const auto u : p.inputs[i]) inputs.push_back(data[u]);
    StageTiming t{p.stages[i].tag, p.stages[i].type, 0.0, inputs.empty() ? 0 : inputs.front()->pointCount(), 0};
    const auto s0 = std::chrono::steady_clock::now();
    try {
      data[i] = inst[i].stage->process(inputs, ctx);
      if (!data[i]) throw Error("produced no data");
    } catch (...) {
      rethrowPrefixed(prefix);
    }
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
    t.points_out = data[i]->pointCount();
    ctx.timings.push_back(t);
    // Free data nobody reads any more.
    for (const auto u : p.inputs[i])
      if (--consumers[u] == 0) data[u].reset();
  }
  for (const auto i : p.order) {
    try {
      inst[i].stage->finish(ctx);
    } catch (...) {
      rethrowPrefixed(p.file + ": " + stageLabel(p.stages[i]) + ": ");
    }
  }
  staged.commit();
  result.outputs = ctx.outputs();
  result.stages = ctx.timings;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

// ---- Stage support ------------------------------------------------------------------------

std::size_t PipelineData::pointCount() const {
  if (cloud) return cloud->validCount();
  if (image) return image->validCount();
  return 0;
}

StageContext::StageContext(std::string out_dir, std::string stem, std::string pipeline_file, StagedOutputs& outputs)
    : out_dir_(std::move(out_dir)), stem_(std::move(stem)), pipeline_file_(std::move(pipeline_file)), outputs_(outputs) {}

std::string StageContext::resolveOutput(const std::string& pattern) const {
  std::string s = pattern;
  for (std::size_t pos = s.find("{stem}"); pos != std::string::npos; pos = s.find("{stem}", pos + stem_.size()))
    s.replace(pos, 6, stem_);
  if (!s.empty() && s[0] != '/' && !out_dir_.empty() && out_dir_ != ".") s = out_dir_ + "/" + s;
  return s;
}

std::string StageContext::stageOutput(const std::string& target) {
  targets_.push_back(target);
  return outputs_.stage(target);
}

}  // namespace rangenav
