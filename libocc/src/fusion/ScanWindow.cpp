#include "occ/fusion/ScanWindow.hpp"

#include <algorithm>

#include "occ/core/Error.hpp"

namespace occ::fusion {

ScanWindow MakeWindow(int anchor, int num_scans, int past, int future) {
    if (anchor < 0 || anchor >= num_scans)
        Fail("scan window: anchor ", anchor, " outside 0..", num_scans - 1);
    ScanWindow w;
    w.anchor = anchor;
    // Official KittiReader::retrieve: t from min(N-1, a+1) while t < min(N, a+future+1). At the
    // last scan this yields the anchor itself, even with future = 0.
    for (int t = std::min(num_scans - 1, anchor + 1); t < std::min(num_scans, anchor + future + 1);
         ++t) {
        w.future.push_back(t);
    }
    for (int t = anchor - 1; t >= std::max(0, anchor - past); --t) w.past.push_back(t);
    return w;
}

std::vector<int> ScanWindow::LabelScans() const {
    std::vector<int> scans{anchor};
    scans.insert(scans.end(), future.begin(), future.end());
    scans.insert(scans.end(), past.begin(), past.end());
    return scans;
}

std::vector<int> ScanWindow::OriginScans() const {
    std::vector<int> scans = future;
    scans.insert(scans.end(), past.begin(), past.end());
    return scans;
}

}  // namespace occ::fusion
