// stages and run: the pipeline verbs.
#include <csignal>
#include <cstdio>
#include <iostream>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Format.hpp"
#include "core/Json.hpp"
#include "pipeline/Pipeline.hpp"
#include "pipeline/Registry.hpp"

namespace rangenav::cli {

void addStagesCommand(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("stages", "List every pipeline stage with its parameters (name, type, unit, default, help)");
  auto markdown = std::make_shared<bool>(false);
  c->add_flag("--json", *json, "Print the list as JSON (as the global --json does)");
  c->add_flag("--markdown", *markdown, "Print the stage reference of docs/pipeline.md (Markdown, made from the JSON)");
  c->callback([json, markdown]() {
    std::cout << (*markdown ? stagesMarkdown() : (*json || console().json) ? stagesJson() + "\n" : stagesTable());
  });
}

void addRunCommand(CLI::App& app) {
  struct Opts {
    std::string pipeline, out = ".";
    std::vector<std::string> inputs, sets;
    bool validate = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("run", "Run a pipeline file (YAML list of stages; see docs/pipeline.md)");
  c->add_option("pipeline", o->pipeline, "Pipeline YAML file")->required();
  c->add_option("inputs", o->inputs, "Input files: each replaces the first reader's filename, one run per input");
  c->add_option("-o,--out,--output", o->out, "Directory for writer outputs with relative names")->capture_default_str();
  c->add_option("--set", o->sets, "Override a parameter: TAG.PARAM=VALUE (VALUE in YAML: 7, true, [0, 0, 1]); repeat for more")
      ->allow_extra_args(false);
  c->add_flag("--validate", o->validate, "Check the pipeline (stages, parameters, inputs, file names) without running it");
  auto batch = addBatchOptions(*c);  // --inputs, -j, --resume, --shard, --shards (apps/cmd_batch.cpp)
  c->callback([o, batch]() {
    if (batch->active()) return runBatchCommand(*batch, o->pipeline, o->sets, o->inputs, o->out, o->validate);
    stopCooperatively();  // SIGINT/SIGTERM: runPipeline stops between stages, leaving nothing behind
    const Pipeline p = loadPipeline(o->pipeline, o->sets);
    if (!o->validate) removeStaleTemporaries(o->out);  // left by killed runs whose process is gone
    std::vector<std::string> inputs = o->inputs;
    if (inputs.empty()) inputs.push_back("");
    const int test_signal = o->validate ? 0 : testSignalAfterFirstInput();
    // One JSON document at the end with --json; the text line of each input as soon as it is done.
    ResultJson j;
    j["pipeline"] = o->pipeline;
    j[o->validate ? "validated" : "runs"] = ResultJson::array();
    ResultJson& items = j[o->validate ? "validated" : "runs"];
    for (const auto& input : inputs) {
      RunOptions ro;
      ro.input = input;
      ro.out_dir = o->out;
      ResultJson item;
      ResultText text;
      if (o->validate) {
        validatePipeline(p, ro);
        item = {{"pipeline", o->pipeline}, {"valid", true}, {"stages", p.stages.size()}, {"input", input}};
        text = [](const ResultJson& v) {
          const std::string in = v["input"].get<std::string>();
          return v["pipeline"].get<std::string>() + ": valid (" + v["stages"].dump() + " stages" +
                 (in.empty() ? "" : ", input " + in) + ")\n";
        };
      } else {
        const RunResult r = runPipeline(p, ro);
        item = {{"pipeline", o->pipeline}, {"input", r.input}, {"stages", r.stages.size()}, {"seconds", r.seconds},
                {"outputs", r.outputs}, {"stage_timings", ResultJson::array()}};
        for (const StageTiming& t : r.stages)
          item["stage_timings"].push_back({{"tag", t.tag}, {"type", t.type}, {"seconds", t.seconds},
                                           {"points_in", t.points_in}, {"points_out", t.points_out}});
        text = [](const ResultJson& v) {
          std::string t = "ran " + v["pipeline"].get<std::string>() + " on " + v["input"].get<std::string>() + ": " +
                          v["stages"].dump() + " stages in " + formatDuration(num(v["seconds"]));
          for (std::size_t k = 0; k < v["outputs"].size(); ++k) t += (k ? ", " : " -> ") + v["outputs"][k].get<std::string>();
          return t + "\n";
        };
      }
      if (!console().json) {
        std::fputs(text(item).c_str(), stdout);
        std::fflush(stdout);
      }
      item.erase("pipeline");  // named once, at the top
      items.push_back(item);
      if (test_signal != 0 && &input == &inputs.front()) ::raise(test_signal);
    }
    if (console().json) printResult(dumpJson(j) + "\n", dumpJson(j));
  });
}

}  // namespace rangenav::cli
