#include <gtest/gtest.h>

#include "onnx_import.h"

namespace synet {
namespace {

TEST(InputShapeArg, ParsesOneAndSeveral) {
  ImportOptions o;
  ASSERT_TRUE(parse_input_shape_arg("image:1x3x240x320", &o).ok());
  ASSERT_TRUE(parse_input_shape_arg("a:2,b:4x5", &o).ok());
  ASSERT_EQ(o.input_shapes.size(), 3u);
  EXPECT_EQ(o.input_shapes[0].first, "image");
  EXPECT_EQ(o.input_shapes[0].second, (Shape{1, 3, 240, 320}));
  EXPECT_EQ(o.input_shapes[2].second, (Shape{4, 5}));
}

TEST(InputShapeArg, NameMayContainColons) {
  ImportOptions o;
  ASSERT_TRUE(parse_input_shape_arg("input:0:1x3", &o).ok());
  EXPECT_EQ(o.input_shapes[0].first, "input:0");
}

TEST(InputShapeArg, RejectsBadSyntax) {
  for (const char* bad : {"image", ":1x3", "image:", "image:1x", "image:x3", "image:1x-3", "image:1x0",
                          "image:1xa", "image:1x2x3x4x5x6x7x8x9", "image:99999999999999999999"}) {
    ImportOptions o;
    Status s = parse_input_shape_arg(bad, &o);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find(bad), std::string::npos) << bad << ": " << s.message();
  }
}

TEST(InputShapeArg, RejectsDuplicates) {
  std::vector<std::string> args{"a:1", "a:2"};
  auto o = parse_input_shape_args(args);
  ASSERT_FALSE(o.ok());
  EXPECT_NE(o.status().message().find("'a' given twice"), std::string::npos);
}

}  // namespace
}  // namespace synet
