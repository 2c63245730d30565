#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/schema.h"

using namespace xyolo::dataset;
using namespace xyolo::testing;

TEST(Schemas, EverySchemaFileIsEmbeddedAndParses) {
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(source_dir()) / "schemas")) {
    if (entry.path().extension() != ".json") continue;
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(schema_text(name), read_text(entry.path())) << name << " is stale in the build";
    EXPECT_NO_THROW(nlohmann::json::parse(schema_text(name))) << name;
  }
  EXPECT_THROW(schema_text("nope.schema.json"), std::invalid_argument);
}

TEST(Schemas, WhatConvertWritesMatchesItsSchemas) {
  TempDir dir;
  write_text(dir.path() / "e.yaml",
             "images:\n  1-a.png:\n    width: 64\n    height: 48\n    annotations:\n"
             "    - {type: ball, in_image: true, vector: [[1,2],[10,12]]}\n"
             "    - {type: robot, in_image: true, vector: [[1,2],[10,12]]}\n"
             "  2-b.png: {width: 64, height: 48, annotations: []}\n");
  DatasetOptions options;
  options.use_images = false;
  Report report;
  const PreparedDataset data = prepare_dataset({{dir.str("e.yaml"), ""}}, options, report);
  ASSERT_TRUE(report.ok(true)) << report.summary(true);
  const WriteSummary summary = write_darknet_dataset(data, dir.str("out"), options, {}, report);
  const auto dataset = nlohmann::json::parse(read_text(dir.path() / "out/dataset.json"));
  const auto validation = nlohmann::json::parse(read_text(dir.path() / "out/validation.json"));
  EXPECT_TRUE(validate_against_schema(dataset, "dataset.schema.json").empty());
  EXPECT_TRUE(validate_against_schema(validation, "validation-report.schema.json").empty());
  EXPECT_EQ(dataset["sources"][0]["sha256"], data.exports[0].sha256);
  EXPECT_EQ(validation["counts"]["dropped_by_type"]["robot"], 1);
  EXPECT_EQ(dataset["train"]["images"].get<int>() + dataset["test"]["images"].get<int>(), 2);
  // And a broken one is caught: the schemas are not empty promises.
  nlohmann::json broken = validation;
  broken["problems"].push_back(
      {{"severity", "fatal"}, {"file", "x"}, {"line", 1}, {"message", "m"}});
  EXPECT_FALSE(validate_against_schema(broken, "validation-report.schema.json").empty());
}
