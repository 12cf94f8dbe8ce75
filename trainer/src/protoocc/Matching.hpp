#pragma once

// The assignment of ProtoOcc's class queries to the classes present in a scene (shared/spec/
// protoocc.md: Hungarian matching with costs class 2, mask BCE 5, dice 5). Plain C++, no LibTorch:
// the cost matrix is small (20 queries x the classes present) and solved on the CPU.
#include <utility>
#include <vector>

namespace occ::train {

/// A minimum-cost assignment of a rows x cols cost matrix (row-major): min(rows, cols) pairs
/// (row, col), each row and each column used at most once, sorted by row, with the smallest total
/// cost. The same rule as scipy.optimize.linear_sum_assignment (its tests are the oracle). Costs
/// must be finite; occ::Error otherwise, or when cost.size() != rows * cols.
std::vector<std::pair<int, int>> SolveAssignment(const std::vector<double>& cost, int rows,
                                                 int cols);

}  // namespace occ::train
