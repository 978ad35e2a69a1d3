#include "pipeline/Pipeline.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <new>
#include <set>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Interrupt.hpp"
#include "core/Paths.hpp"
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
      const std::string key = yamlKey(file, kv.first);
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
          s.params.push_back(rawParam(yamlKey(file, kv.first), kv.second, yamlPlace(file, kv.first), stageLabel(s)));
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

std::string firstInput(const PipelineInstance& inst) {
  for (const auto& i : inst.stages)
    if (std::string* fn = i.stage->inputFilename()) return *fn;
  return "";
}

/// Rethrows the current exception with `prefix` (and the staged temporaries' paths in its message
/// replaced by their targets'), keeping its type.
[[noreturn]] void rethrowPrefixed(const std::string& prefix, const StagedOutputs& staged) {
  const auto text = [&](const std::exception& e) { return prefix + staged.withTargetNames(e.what()); };
  try {
    throw;
  } catch (const Interrupted&) {
    throw;
  } catch (const ConfigError& e) {
    throw ConfigError(text(e));
  } catch (const FormatError& e) {
    throw FormatError(text(e));
  } catch (const DegenerateError& e) {
    throw DegenerateError(text(e));
  } catch (const InputError& e) {
    throw InputError(text(e));
  } catch (const IoError& e) {
    throw IoError(text(e));
  } catch (const Error& e) {
    throw Error(text(e));
  } catch (const std::bad_alloc&) {
    throw Error(prefix + "out of memory");
  } catch (const std::exception& e) {
    throw Error(prefix + "unexpected error: " + staged.withTargetNames(e.what()));
  } catch (...) {
    throw Error(prefix + "unexpected error");
  }
}

}  // namespace

PipelineInstance instantiatePipeline(const Pipeline& p, const RunOptions& o, bool input_may_come_later) {
  PipelineInstance out;
  bool first_reader = true;
  for (const auto& s : p.stages) {
    StageInstance in;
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
    out.stages.push_back(std::move(in));
  }
  out.input = firstInput(out);
  return out;
}

std::vector<PlannedOutput> plannedOutputs(const PipelineInstance& inst, const Pipeline& p, const std::string& out_dir,
                                          const std::string& stem) {
  StagedOutputs none;
  const StageContext ctx(out_dir, stem, p.file, none);
  std::vector<PlannedOutput> out;
  std::map<std::string, std::size_t> by_path;  // path -> index into out
  for (std::size_t i = 0; i < inst.stages.size(); ++i) {
    for (const auto& spec : inst.stages[i].stage->outputs()) {
      if (spec.pattern.empty()) continue;
      PlannedOutput o{ctx.resolveOutput(spec.pattern), i, spec.key, spec.pattern.find("{stem}") != std::string::npos};
      const auto [it, fresh] = by_path.emplace(o.path, out.size());
      if (!fresh) {
        const PlannedOutput& first = out[it->second];
        const std::string as = first.stage == i ? "as its key '" + first.key + "' does" : "as " + stageLabel(p.stages[first.stage]) + " does";
        throw ConfigError(inst.stages[i].params->error(spec.key, "writes '" + o.path + "', " + as));
      }
      out.push_back(std::move(o));
    }
  }
  return out;
}

void validatePipeline(const Pipeline& p, const RunOptions& o) {
  const PipelineInstance inst = instantiatePipeline(p, o, true);
  (void)plannedOutputs(inst, p, o.out_dir, stemOf(inst.input));
}

namespace {
/// True when `out` counts the very buffer `in` counts (PipelineData::pointCount: the cloud if
/// there is one, else the image), so its count is the input's.
bool sameCountedBuffer(const PipelineData& out, const PipelineData& in) {
  if (out.cloud || in.cloud) return out.cloud.sharesWith(in.cloud);
  if (out.image || in.image) return out.image.sharesWith(in.image);
  return true;
}
}  // namespace

RunResult runPipeline(const Pipeline& p, const RunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  PipelineInstance inst = instantiatePipeline(p, o);
  RunResult result;
  result.input = inst.input;
  std::vector<std::string> declared;
  for (const auto& po : plannedOutputs(inst, p, o.out_dir, stemOf(result.input))) declared.push_back(po.path);
  CreatedDirectories dirs(o.out_dir);  // removed again (if empty) unless the run succeeds
  StagedOutputs staged;                // destroyed first: a failed run's temporaries go before its directory
  StageContext ctx(o.out_dir, stemOf(result.input), p.file, staged);
  ctx.input = result.input;
  ctx.declareOutputs(std::move(declared));

  std::vector<DataPtr> data(p.stages.size());
  std::vector<std::size_t> counts(p.stages.size(), 0);  // each stage's points_out
  std::vector<std::size_t> consumers(p.stages.size(), 0);
  for (const auto& in : p.inputs)
    for (const auto u : in) ++consumers[u];
  for (const auto i : p.order) {
    const std::string prefix = p.file + ": " + stageLabel(p.stages[i]) + ": ";
    throwIfStopRequested("before " + stageLabel(p.stages[i]) + " of " + p.file + (result.input.empty() ? "" : " on " + result.input));
    std::vector<DataPtr> inputs;
    for (const auto u : p.inputs[i]) inputs.push_back(data[u]);
    StageTiming t{p.stages[i].tag, p.stages[i].type, 0.0, inputs.empty() ? 0 : counts[p.inputs[i].front()], 0};
    const auto s0 = std::chrono::steady_clock::now();
    try {
      data[i] = inst.stages[i].stage->process(inputs, ctx);
      if (!data[i]) throw Error("produced no data");
    } catch (...) {
      rethrowPrefixed(prefix, staged);
    }
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
    // A stage that hands its input's cloud (or image) on unchanged has its input's count: the
    // buffers are immutable, so the same storage means the same points (a 512 x 512 count is a
    // pass over 4 MB, and most stages pass the buffer on).
    t.points_out = !inputs.empty() && sameCountedBuffer(*data[i], *inputs.front()) ? t.points_in : data[i]->pointCount();
    counts[i] = t.points_out;
    ctx.timings.push_back(t);
    // Free data nobody reads any more.
    for (const auto u : p.inputs[i])
      if (--consumers[u] == 0) data[u].reset();
  }
  for (const auto i : p.order) {
    try {
      inst.stages[i].stage->finish(ctx);
    } catch (...) {
      rethrowPrefixed(p.file + ": " + stageLabel(p.stages[i]) + ": ", staged);
    }
  }
  throwIfStopRequested("before the outputs of " + p.file + (result.input.empty() ? "" : " on " + result.input) + " were renamed into place");
  staged.commit();
  dirs.keep();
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

void StageContext::declareOutputs(std::vector<std::string> targets) {
  declared_ = std::move(targets);
  check_declared_ = true;
}

std::string StageContext::stageOutput(const std::string& target) {
  if (check_declared_ && std::find(declared_.begin(), declared_.end(), target) == declared_.end())
    throw Error("writes '" + target + "', which no stage declared (a stage must list every file it writes in Stage::outputs())");
  targets_.push_back(target);
  return outputs_.stage(target);
}

}  // namespace rangenav
