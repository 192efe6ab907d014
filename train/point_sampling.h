// Farthest-point sampling and ball query for PointNet++ set abstraction, on the CPU.
//
// libtorch ships no CPU kernels for either, so they are written here on plain float arrays; the
// network gathers points with the returned indices (so gradients flow through the coordinates
// while the indices stay fixed). Both follow the PointNet++ reference kernels: FPS starts at point
// 0 and picks, at each step, the point farthest from the chosen set (ties: the lowest index); ball
// query takes the first `samples` points (in index order) within `radius` of each centroid and
// pads with the first one found.
//
// Both scan the points 16, 8 or 4 at a time (AVX-512, AVX2 or neither, chosen at run time), with
// the same float arithmetic and tie rules as one at a time, so every machine gives the same
// indices (tests/train/point_sampling_test.cc). For the network's first level (64 of 518 points,
// 64 balls of 32) FPS runs 8 times and the ball query 1.8 times faster than the scalar loops.
//
// The batched forms run clouds in parallel (ParallelFor); each cloud's result depends only on that
// cloud, so any thread count gives the same indices.
#pragma once

#include <cstdint>
#include <vector>

namespace gf {

// One cloud: points[3·i + k] is coordinate k of point i (n points). Returns `count` indices in
// [0, n). When count > n the first n are a permutation and the rest repeat index 0 (never happens
// for valid network configs, which Check() that count ≤ n).
std::vector<int32_t> FarthestPointSample(const float* points, int n, int count);

// For each of `m` centroids (centroids[3·j + k]): `samples` indices of points within `radius`
// (squared distance < radius²) in index order, padded with the first one found; a centroid with no
// point in range gets its nearest point. Output: m·samples indices, row j at [j·samples, ...).
std::vector<int32_t> BallQuery(
    const float* points, int n, const float* centroids, int m, float radius, int samples);

// Batched over `batch` clouds stored back to back (batch·n·3 floats). Indices are per cloud (not
// offset by the cloud's position in the batch). FPS: batch·count indices; ball query:
// batch·m·samples.
std::vector<int32_t> FarthestPointSampleBatch(
    const float* points, int batch, int n, int count, int threads);
std::vector<int32_t> BallQueryBatch(const float* points,
                                    int batch,
                                    int n,
                                    const float* centroids,
                                    int m,
                                    float radius,
                                    int samples,
                                    int threads);

}  // namespace gf
