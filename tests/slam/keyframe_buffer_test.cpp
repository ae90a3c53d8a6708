// The keyframe buffer's storage (DROID-SLAM's DepthVideo): every slot's encoding is a view of one tensor allocated
// by the first append, and removing a slot moves the later keyframes' data down.
#include "fslam/slam/keyframe_buffer.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

KeyframeData keyframe(int64_t index) {
  KeyframeData kf;
  kf.frame_index = index;
  kf.timestamp = index / 10.0;
  kf.pose = at::zeros({7});
  kf.pose[0] = static_cast<double>(index);
  kf.pose[6] = 1.0;
  kf.disp = at::full({2, 3}, static_cast<double>(index));
  kf.intrinsics = at::ones({4});
  kf.colour = at::full({3, 2, 3}, index, at::kByte);
  // A feature map and a scalar, as the sources keep (network: [128, h, w]; oracle: a bool flag).
  kf.encoding = {at::full({4, 2, 3}, static_cast<double>(index)), at::Tensor(), at::scalar_tensor(index % 2 == 0)};
  return kf;
}

TEST(KeyframeBuffer, EncodingsAreViewsOfOnePreallocatedTensorAndRemovalShiftsThem) {
  KeyframeBuffer buffer(4, 2, 3);
  for (int64_t k = 0; k < 3; ++k) buffer.append(keyframe(k));
  const float* first = buffer.encoding(0)[0].data_ptr<float>();
  EXPECT_EQ(buffer.encoding(1)[0].data_ptr<float>(), first + 4 * 2 * 3) << "slot 1 is not the storage's next row";
  EXPECT_EQ(buffer.encoding(2)[0].data_ptr<float>(), first + 2 * 4 * 2 * 3);
  EXPECT_FALSE(buffer.encoding(1)[1].defined());
  EXPECT_TRUE(buffer.encoding(2)[2].item<bool>());

  buffer.remove(1);
  ASSERT_EQ(buffer.size(), 2);
  EXPECT_EQ(buffer.frame_index(1), 2);
  EXPECT_EQ(buffer.encoding(1)[0].data_ptr<float>(), first + 4 * 2 * 3) << "a slot keeps its place in the storage";
  EXPECT_TRUE(at::equal(buffer.encoding(1)[0], at::full({4, 2, 3}, 2.0)));
  EXPECT_TRUE(buffer.encoding(1)[2].item<bool>());
  EXPECT_EQ(buffer.poses()[1][0].item<float>(), 2.0f);
  EXPECT_TRUE(at::equal(buffer.disps()[1], at::full({2, 3}, 2.0)));
  EXPECT_TRUE(at::equal(buffer.colour(1), at::full({3, 2, 3}, 2, at::kByte)));
  EXPECT_EQ(buffer.colours().size(0), 2);
}

TEST(KeyframeBuffer, AnEncodingUnlikeTheFirstKeyframesIsRejected) {
  KeyframeBuffer buffer(4, 2, 3);
  buffer.append(keyframe(0));
  KeyframeData other = keyframe(1);
  other.encoding[0] = at::zeros({5, 2, 3});
  EXPECT_THROW(buffer.append(other), Error);
  other = keyframe(1);
  other.encoding.pop_back();
  EXPECT_THROW(buffer.append(other), Error);
}

}  // namespace
}  // namespace fslam::slam
