#pragma once

// Private to the trainer: one factory per method, called by MakeMethod (methods/Method.cpp).
#include <memory>

#include "methods/Method.hpp"

namespace occ::train {

std::unique_ptr<Method> MakeAgce(MethodParams params, const MethodSetup& setup);
std::unique_ptr<Method> MakeAnl(MethodParams params, const MethodSetup& setup);
std::unique_ptr<Method> MakeJal(MethodParams params, const MethodSetup& setup);
std::unique_ptr<Method> MakeVbl(MethodParams params, const MethodSetup& setup);
std::unique_ptr<Method> MakeSntd(MethodParams params, const MethodSetup& setup);
std::unique_ptr<Method> MakeDprOcc(MethodParams params, const MethodSetup& setup,
                                   const SscBackbone& model);

}  // namespace occ::train
