// The embedded demo datasets (datasets/<name>/) are what `toolframe synth demos` writes: the
// committed copies are regenerated here and compared, and they validate.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/test_util.h"
#include "synth/synth_test_util.h"
#include "toolframe/dataset/validate.h"
#include "toolframe/synth/demos.h"

namespace toolframe::synth {
namespace {

namespace fs = std::filesystem;
using toolframe::testing::SourceDir;
using toolframe::testing::TempDir;

TEST(DemoDatasets, CommittedCopiesAreWhatTheGeneratorWrites) {
  for (const DemoDataset& demo : DemoDatasets()) {
    SCOPED_TRACE(demo.name);
    const fs::path committed = SourceDir() / "datasets" / demo.name;
    ASSERT_TRUE(fs::is_directory(committed)) << "run scripts/make_demo_datasets.sh";
    TempDir tmp;
    const fs::path fresh = tmp.path() / demo.name;
    WriteDemoDataset(demo.name, fresh);
    int files = 0, identical = 0;
    for (const auto& entry : fs::recursive_directory_iterator(fresh)) {
      if (!entry.is_regular_file()) continue;
      const fs::path relative = fs::relative(entry.path(), fresh);
      ++files;
      ASSERT_TRUE(fs::exists(committed / relative)) << relative << " is not committed";
      const std::string a = testing::FileBytes(entry.path());
      const std::string b = testing::FileBytes(committed / relative);
      if (a == b) {
        ++identical;
        continue;
      }
      // Manifests, truth and calibration depend on no floating-point rendering: exact.
      const std::string ext = relative.extension().string();
      ASSERT_TRUE(ext == ".png" || ext == ".jpg") << relative << " differs";
      // Images: the same bytes on the machine that committed them (scripts/make_demo_datasets.sh
      // --check); another CPU's llvmpipe may round a shading step differently (FMA, vector width),
      // so here they must agree to within JPEG re-encoding of a one-level change: mean absolute
      // difference below 0.5 levels and no pixel off by more than 24 (or 5 mm of depth).
      const cv::Mat x = cv::imread(entry.path().string(), cv::IMREAD_UNCHANGED);
      const cv::Mat y = cv::imread((committed / relative).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(x.size(), y.size()) << relative;
      ASSERT_EQ(x.type(), y.type()) << relative;
      cv::Mat diff;
      cv::absdiff(x, y, diff);
      double max_diff = 0.0;
      cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
      EXPECT_LT(cv::mean(diff.reshape(1))[0], 0.5) << relative;
      EXPECT_LE(max_diff, 24.0) << relative;
    }
    // No stale files either: the committed folder has exactly what the generator writes.
    int committed_files = 0;
    for (const auto& entry : fs::recursive_directory_iterator(committed))
      committed_files += entry.is_regular_file() ? 1 : 0;
    EXPECT_EQ(committed_files, files);
    RecordProperty(demo.name + "_identical_files",
                   std::to_string(identical) + "/" + std::to_string(files));
    std::cout << demo.name << ": " << identical << " of " << files << " files byte-identical\n";

    dataset::ValidateOptions validate;
    validate.progress = false;
    EXPECT_TRUE(dataset::ValidateDataset(committed, validate).ok());
  }
}

TEST(DemoDatasets, UnknownNameIsAnError) {
  TempDir tmp;
  EXPECT_THROW(WriteDemoDataset("drill", tmp.path() / "x"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(tmp.path() / "x"));
}

}  // namespace
}  // namespace toolframe::synth
