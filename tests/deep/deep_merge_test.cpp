// Merging render passes: channel union, region union, tidy result, values by hand.
#include "multirig/deep/deep_merge.h"

#include <gtest/gtest.h>

#include "multirig/deep/deep_sample_rules.h"
#include "multirig/base/error.h"
#include "multirig/deep/flatten.h"

namespace multirig {
namespace {

TEST(MergePasses, TwoPassesDifferentChannelsAndRegions) {
    // Pass P: pixels x = 0, 1 of row 0; channels R (half), A, Z; point samples.
    DeepRowsBuilder bp(Bounds{0, 0, 2, 1},
                       {{"R", SampleType::Half}, {"A", SampleType::Half}, {"Z", SampleType::Float}});
    {
        size_t s = bp.add_sample();  // x = 0
        bp.set(0, s, 0.3f), bp.set(1, s, 0.4f), bp.set(2, s, 7.0f);
        bp.end_pixel();
        s = bp.add_sample();  // x = 1: point at 2, a 0.5, R 0.5
        bp.set(0, s, 0.5f), bp.set(1, s, 0.5f), bp.set(2, s, 2.0f);
        bp.end_pixel();
    }
    DeepRows p = std::move(bp).finish();
    // Pass Q: pixels x = 1, 2; channels G (float), A, Z, ZBack, id (uint); R is half in P.
    DeepRowsBuilder bq(Bounds{1, 0, 3, 1},
                       {{"G", SampleType::Float}, {"A", SampleType::Float}, {"Z", SampleType::Float},
                        {"ZBack", SampleType::Float}, {"id", SampleType::Uint}});
    {
        size_t s = bq.add_sample();  // x = 1: volume [1, 3), a 0.75, G 0.3, id 9
        bq.set(0, s, 0.3f), bq.set(1, s, 0.75f), bq.set(2, s, 1.0f), bq.set(3, s, 3.0f);
        bq.set_id(4, s, 9);
        bq.end_pixel();
        bq.end_pixel();  // x = 2: empty
    }
    DeepRows q = std::move(bq).finish();

    const DeepRows* passes[] = {&p, &q};
    DeepRows m = merge_passes(passes, 1);
    EXPECT_EQ(m.region, (Bounds{0, 0, 3, 1}));
    ASSERT_EQ(m.channels.size(), 6u);
    // union in first-appearance order; A is half in P and float in Q -> float
    EXPECT_EQ(m.channels[0].spec, (ChannelSpec{"R", SampleType::Half}));
    EXPECT_EQ(m.channels[1].spec, (ChannelSpec{"A", SampleType::Float}));
    EXPECT_EQ(m.channels[3].spec, (ChannelSpec{"G", SampleType::Float}));
    EXPECT_EQ(m.channels[5].spec, (ChannelSpec{"id", SampleType::Uint}));
    EXPECT_TRUE(is_tidy(m));
    EXPECT_EQ(m.sample_count(0, 0), 1u);
    EXPECT_EQ(m.sample_count(2, 0), 0u);
    // x = 1: the point at 2 splits the volume [1,3) in halves: each a = 1 - 0.25^0.5 = 0.5,
    // G = 0.3 * 0.5/0.75 = 0.2. Order: [1,2), point 2, [2,3).
    ASSERT_EQ(m.sample_count(1, 0), 3u);
    uint64_t s0 = m.first_sample(1, 0);
    auto v = [&](const char* ch, int i) { return m.channels[size_t(m.find(ch))].values[s0 + uint64_t(i)]; };
    auto id = [&](int i) { return m.channels[5].ids[s0 + uint64_t(i)]; };
    EXPECT_EQ(v("Z", 0), 1.0f);
    EXPECT_EQ(v("ZBack", 0), 2.0f);
    EXPECT_EQ(v("Z", 1), 2.0f);
    EXPECT_EQ(v("ZBack", 1), 2.0f);  // missing ZBack = Z
    EXPECT_EQ(v("Z", 2), 2.0f);
    EXPECT_EQ(v("ZBack", 2), 3.0f);
    EXPECT_NEAR(v("A", 0), 0.5, 1e-6);
    EXPECT_NEAR(v("G", 0), 0.2, 1e-6);
    EXPECT_EQ(v("R", 0), 0.0f);
    EXPECT_NEAR(v("A", 1), 0.5, 1e-6);
    EXPECT_EQ(v("G", 1), 0.0f);
    EXPECT_NEAR(v("R", 1), 0.5, 1e-6);
    EXPECT_NEAR(v("A", 2), 0.5, 1e-6);
    EXPECT_NEAR(v("G", 2), 0.2, 1e-6);
    EXPECT_EQ(id(0), 9u);
    EXPECT_EQ(id(1), 0u);
    EXPECT_EQ(id(2), 9u);

    // Flattened: A = 0.5 + 0.5*0.5 + 0.25*0.5 = 0.875; R = 0.5*0.5 = 0.25;
    // G = 0.2 + 0.25*0.2 = 0.25; Z = 1 (first non-zero alpha).
    FlattenStats st;
    FlatImage f = flatten(m, m.region, &st, 1);
    EXPECT_NEAR(f.at(f.find("A"), 1, 0), 0.875, 1e-6);
    EXPECT_NEAR(f.at(f.find("R"), 1, 0), 0.25, 1e-6);
    EXPECT_NEAR(f.at(f.find("G"), 1, 0), 0.25, 1e-6);
    EXPECT_EQ(f.at(f.find("Z"), 1, 0), 1.0f);
    EXPECT_TRUE(st.dropped_uint);
    EXPECT_EQ(f.find("id"), -1);
}

TEST(MergePasses, UintAgainstFloatIsAnError) {
    DeepRowsBuilder a(Bounds{0, 0, 1, 1}, {{"A", SampleType::Half}, {"Z", SampleType::Float},
                                            {"id", SampleType::Uint}});
    a.end_pixel();
    DeepRowsBuilder b(Bounds{0, 0, 1, 1}, {{"A", SampleType::Half}, {"Z", SampleType::Float},
                                            {"id", SampleType::Float}});
    b.end_pixel();
    DeepRows ra = std::move(a).finish(), rb = std::move(b).finish();
    const DeepRows* passes[] = {&ra, &rb};
    EXPECT_THROW(merge_passes(passes), Error);
    DeepRowsBuilder c(Bounds{0, 0, 1, 1}, {{"A", SampleType::Half}});
    c.end_pixel();
    DeepRows rc = std::move(c).finish();
    const DeepRows* noz[] = {&rc};
    EXPECT_THROW(merge_passes(noz), Error);
}

}  // namespace
}  // namespace multirig
