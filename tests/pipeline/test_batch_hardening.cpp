// Regression test for issue 12 (hardening) in batch runs: an input whose error message quotes
// bytes of the file that are not UTF-8. Was: nlohmann::json's dump threw type_error.316, the
// command ended with exit 1, no batch-manifest.json and no record for that input.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

#include "pipeline/Batch.hpp"
#include "tests/pipeline/test_batch_util.hpp"

namespace rangenav {
namespace {

using namespace batchtest;

TEST(BatchHardening, AnErrorQuotingNonUtf8BytesIsStillRecordedAndTheManifestWritten) {
  const std::string d = tmpDir("utf8");
  const std::string in = makeInputs(d, 3);
  // A PCD header line whose keyword holds 0xFF 0xFE: the error quotes it.
  writeText(in + "/c001.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS\xff\xfe x y z\n");
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  o.threads = 1;
  const BatchResult r = runBatch(cropPipeline(d), o);
  EXPECT_EQ(r.ok, 2u);
  EXPECT_EQ(r.failed, 1u);
  const auto m = readJson(r.manifest);  // parses: the file is valid UTF-8
  EXPECT_EQ(m["counts"]["failed"], 1);
  const auto& bad = m["inputs"][1];
  EXPECT_EQ(bad["status"], "failed");
  const std::string err = bad["error"].get<std::string>();
  EXPECT_NE(err.find("c001.pcd"), std::string::npos) << err;
  EXPECT_NE(err.find("FIELDS\xef\xbf\xbd\xef\xbf\xbd"), std::string::npos) << err;  // 0xFF 0xFE -> two U+FFFD
  const auto rec = readJson(d + "/out/c001.batch.json");
  EXPECT_EQ(rec["status"], "failed");
  EXPECT_EQ(rec["error"].get<std::string>(), err);
  EXPECT_EQ(m["inputs"][0]["status"], "ok");
  EXPECT_EQ(m["inputs"][2]["status"], "ok");
}

TEST(BatchHardening, TheCliExitsWithTheFailedInputsStatusNotAnInternalError) {
  const std::string d = tmpDir("utf8cli");
  const std::string in = makeInputs(d, 2);
  writeText(in + "/c000.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS\xff x y z\n");
  writeText(d + "/crop.yaml", kCropPipeline);
  const testsupport::CliRun r =
      testsupport::runCli("batch " + d + "/crop.yaml --inputs '" + in + "/*.pcd' --out " + d + "/out -j 1");
  EXPECT_EQ(r.status, 1) << r.err;  // some input failed (not 1 from an internal error: see the message)
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("1 ok, 1 failed"), std::string::npos) << r.out;
  EXPECT_TRUE(exists(d + "/out/batch-manifest.json")) << r.err;
  const auto m = readJson(d + "/out/batch-manifest.json");
  EXPECT_EQ(m["counts"]["failed"], 1);
  EXPECT_EQ(m["counts"]["ok"], 1);
}

}  // namespace
}  // namespace rangenav
