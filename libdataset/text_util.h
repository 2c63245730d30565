// Small text helpers shared by the readers (private to libdataset).
#pragma once

#include <string>
#include <vector>

namespace xyolo::dataset {

std::string trim(const std::string& text);
std::vector<std::string> split(const std::string& text, char separator);
std::string to_lower(std::string text);
// Whole file as text; throws InputError naming the file when it cannot be read.
std::string read_text_file(const std::string& path);
// Parses a whole string as a number; false when anything else is there.
bool parse_double(const std::string& text, double& value);
bool parse_int(const std::string& text, int& value);

}  // namespace xyolo::dataset
