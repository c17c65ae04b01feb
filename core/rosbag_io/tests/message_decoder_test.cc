// The definition-driven decoder against roscpp's own serialisation of the same messages, and
// the assumed definitions of the authors' custom messages pinned by their MD5 sums.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <ros/serialization.h>
#include <sensor_msgs/JointState.h>

#include "cartesian_msgs/CartesianCommand.h"
#include "cloth_segmentation_msgs/ClothMesh.h"
#include "clothmpc/common/error.h"
#include "clothmpc/rosbag_io/message_decoder.h"
#include "mpc_vision/SOMstate.h"

namespace clothmpc::rosbag_io {
namespace {

using ::testing::HasSubstr;

template <class M>
std::vector<uint8_t> Bytes(const M& m) {
  std::vector<uint8_t> b(ros::serialization::serializationLength(m));
  ros::serialization::OStream s(b.data(), static_cast<uint32_t>(b.size()));
  ros::serialization::serialize(s, m);
  return b;
}

template <class M>
nlohmann::json Decoded(const M& m) {
  const MessageLayout l = MessageLayout::Parse(ros::message_traits::DataType<M>::value(),
                                               ros::message_traits::Definition<M>::value());
  const std::vector<uint8_t> b = Bytes(m);
  return l.Decode(b.data(), b.size());
}

// The MD5 sums gencpp computes for the definitions in core/ros_msgs/msg (docs/ros.md lists them):
// a bag whose connection carries another sum was written with another definition, which the
// importer still reads by field name.
TEST(RosMessages, AssumedDefinitionsArePinned) {
  EXPECT_STREQ(ros::message_traits::DataType<cloth_segmentation_msgs::ClothMesh>::value(),
               "cloth_segmentation_msgs/ClothMesh");
  EXPECT_STREQ(ros::message_traits::MD5Sum<cloth_segmentation_msgs::ClothMesh>::value(),
               "f23697a51eaa5e3242bc4872b5905469");
  EXPECT_STREQ(ros::message_traits::MD5Sum<mpc_vision::SOMstate>::value(), "1b04af2ae6b33bda0132a90dba398c7c");
  EXPECT_STREQ(ros::message_traits::MD5Sum<cartesian_msgs::CartesianCommand>::value(),
               "b4ab9e52851e80540607808ee00d2bb9");
}

TEST(MessageDecoder, ClothMeshAsRoscppWritesIt) {
  cloth_segmentation_msgs::ClothMesh m;
  m.header.seq = 7;
  m.header.stamp = ros::Time(1626263536, 514446701);
  m.header.frame_id = "camera_rgb_optical_frame";
  m.x = {0.1f, -0.2f, 0.3f, 0.4f};
  m.y = {1.f, 2.f, 3.f, 4.f};
  m.z = {1.5f, std::numeric_limits<float>::quiet_NaN(), 1.25f, 1.f};
  m.size = 2;
  const nlohmann::json j = Decoded(m);
  EXPECT_EQ(j["header"]["seq"], 7);
  EXPECT_EQ(TimeNs(j["header"]["stamp"]), 1626263536514446701LL);
  EXPECT_EQ(j["header"]["frame_id"], "camera_rgb_optical_frame");
  const std::vector<double> x = Numbers(j, "x"), z = Numbers(j, "z");
  ASSERT_EQ(x.size(), 4u);
  EXPECT_EQ(x[1], static_cast<double>(-0.2f));  // float32 widened exactly
  EXPECT_TRUE(std::isnan(z[1]));
  EXPECT_EQ(j["size"], 2);
}

TEST(MessageDecoder, NestedStandardMessages) {
  cartesian_msgs::CartesianCommand g;
  g.desired_pose.header.stamp = ros::Time(10, 20);
  g.desired_pose.pose.position.x = 0.125;
  g.desired_pose.pose.orientation.w = 1;
  g.duration = 0.01;
  const nlohmann::json j = Decoded(g);
  EXPECT_EQ(j["desired_pose"]["pose"]["position"]["x"], 0.125);
  EXPECT_EQ(j["duration"], 0.01);
  sensor_msgs::JointState s;
  s.name = {"a", "b"};
  s.position = {0.5, -1.5};
  const nlohmann::json js = Decoded(s);
  EXPECT_EQ(js["name"][1], "b");
  EXPECT_EQ(Numbers(js, "position"), (std::vector<double>{0.5, -1.5}));
  EXPECT_TRUE(js["effort"].empty());
}

// Another layout of the same type (size first, unsigned): read by name all the same.
TEST(MessageDecoder, AnotherLayoutOfTheMeshReadsByName) {
  const std::string def =
      "# a comment\nHeader header\nuint32 size   # nodes per side\nfloat32[] x\nfloat32[] y\nfloat32[] z\n"
      "uint8 KIND_RAW=0\n"
      "================================================================================\n"
      "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";
  const MessageLayout l = MessageLayout::Parse("cloth_segmentation_msgs/ClothMesh", def);
  std::vector<uint8_t> b;
  auto put = [&](const void* p, size_t n) { b.insert(b.end(), static_cast<const uint8_t*>(p), static_cast<const uint8_t*>(p) + n); };
  const uint32_t seq = 1, sec = 5, nsec = 6, frame_len = 0, size = 1, one = 1;
  const float x = 0.5f, y = -0.5f, z = 2.0f;
  put(&seq, 4), put(&sec, 4), put(&nsec, 4), put(&frame_len, 4), put(&size, 4);
  put(&one, 4), put(&x, 4), put(&one, 4), put(&y, 4), put(&one, 4), put(&z, 4);
  const nlohmann::json j = l.Decode(b.data(), b.size());
  EXPECT_EQ(j["size"], 1);
  EXPECT_EQ(Numbers(j, "z"), std::vector<double>{2.0});
  EXPECT_EQ(TimeNs(j["header"]["stamp"]), 5000000006LL);
  EXPECT_FALSE(j.contains("KIND_RAW"));
  // Truncated bytes are an error naming the type.
  try {
    l.Decode(b.data(), b.size() - 2);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cloth_segmentation_msgs/ClothMesh: the message ends"));
  }
}

TEST(MessageDecoder, MissingNestedTypeIsNamed) {
  try {
    MessageLayout::Parse("a/B", "a/C c\n");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("a/B: message definition of a/B uses a/C, which the definition does not contain"));
  }
}

}  // namespace
}  // namespace clothmpc::rosbag_io
