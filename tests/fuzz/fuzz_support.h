// Shared by the fuzz targets (libFuzzer; bench/fuzz.sh builds and runs them). Each target hands
// the fuzzer's bytes to one parser, through a file where the parser reads files, and returns 0
// whatever the parser decided, as long as it said so with the error type its header promises.
// Any other exception escapes and libFuzzer reports it, as it reports crashes, leaks, timeouts,
// out-of-memory and sanitizer findings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace xyolo::fuzz {

// A folder of this process's own under $TMPDIR (else /tmp), made once.
const std::string& scratch_dir();

// Writes bytes to scratch_dir()/name and returns its path.
std::string write_scratch(const std::string& name, const uint8_t* data, size_t size);
std::string write_scratch(const std::string& name, const std::string& text);

// The input cut at each "\n====\n" into exactly `count` parts (missing parts are empty, extra
// ones stay in the last): how targets that read several files take them from one input.
std::vector<std::string> split_parts(const uint8_t* data, size_t size, size_t count);

}  // namespace xyolo::fuzz
