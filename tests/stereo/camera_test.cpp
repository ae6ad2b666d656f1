#include "multirig/stereo/camera.h"

#include <gtest/gtest.h>

#include <random>

namespace multirig {

// Projection and its inverse (design.md 2) are each other's inverse, and parallax is x_R - x_L.
TEST(Rig, ProjectionInvertsRayAndGivesParallax) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int n = 0; n < 200; ++n) {
        Camera cam{2048, 858, 1000 + 2000 * u(rng), 1024, 429};
        Rig rig{"r", 0.05 + u(rng), -50 + 150 * u(rng)};
        double X = -20 + 40 * u(rng), z = 1 + 100 * u(rng);
        double xl = rig.project(cam, Eye::Left, X, z);
        double xr = rig.project(cam, Eye::Right, X, z);
        EXPECT_NEAR(rig.ray_x(cam, Eye::Left, xl, z), X, 1e-9 * (1 + std::abs(X)));
        EXPECT_NEAR(rig.ray_x(cam, Eye::Right, xr, z), X, 1e-9 * (1 + std::abs(X)));
        EXPECT_NEAR(xr - xl, rig.parallax(cam, z), 1e-9 * cam.focal_px) << rig.to_string();
    }
}

TEST(Rig, ParallaxVanishesAtConvergence) {
    Camera cam{2048, 858, 1800, 1024, 429};
    Rig rig{"fg", 0.2, 1800 * 0.2 / 10.0};
    EXPECT_NEAR(rig.convergence(cam), 10.0, 1e-12);
    EXPECT_NEAR(rig.parallax(cam, 10.0), 0.0, 1e-12);
    EXPECT_LT(rig.parallax(cam, 5.0), 0.0);
    EXPECT_GT(rig.parallax(cam, 20.0), 0.0);
}

}  // namespace multirig
