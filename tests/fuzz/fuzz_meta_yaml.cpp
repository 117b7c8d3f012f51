// libFuzzer harness: a dataset's meta.yaml (datasets/FORMAT.md), read by the dataset reader's
// readMeta (datasets/src/reader.cpp, the one parser readDataset, validateDataset and the
// streaming readers use). The input is the file's text.
#include "fuzz_common.hpp"
#include "reader_detail.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const proprio::fuzz::InputFile file("meta.yaml");
  file.write(data, size);
  proprio::fuzz::acceptsOrRejects([&] {
    const proprio::data::DatasetMeta meta = proprio::data::detail::readMeta(file.path());
    proprio::fuzz::check(meta.robot.empty() != meta.robot_config.empty(), "a meta names a shipped robot or a robot config");
  });
  return 0;
}
