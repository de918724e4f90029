#include "identify/model/chain_model.hpp"

namespace identify {

const char* ToString(DofKind kind) { return kind == DofKind::kRotation ? "rotation" : "translation"; }

bool ChainModel::IsAncestorOrSelf(int ancestor, int body) const {
  for (int b = body; b >= 0; b = bodies[static_cast<size_t>(b)].parent)
    if (b == ancestor) return true;
  return false;
}

bool ChainModel::Carries(int dof, int body) const {
  if (body < 0) return false;
  return IsAncestorOrSelf(dofs[static_cast<size_t>(dof)].body, body);
}

bool ChainModel::Precedes(int i, int j) const {
  const int bi = dofs[static_cast<size_t>(i)].body, bj = dofs[static_cast<size_t>(j)].body;
  if (bi == bj) return i <= j;
  return IsAncestorOrSelf(bi, bj);
}

int ChainModel::FindBody(const std::string& n) const {
  for (int i = 0; i < num_bodies(); ++i)
    if (bodies[static_cast<size_t>(i)].name == n) return i;
  return -1;
}

int ChainModel::FindDof(const std::string& n) const {
  for (int i = 0; i < num_dofs(); ++i)
    if (dofs[static_cast<size_t>(i)].name == n) return i;
  return -1;
}

int ChainModel::FindPoint(const std::string& n) const {
  for (int i = 0; i < static_cast<int>(points.size()); ++i)
    if (points[static_cast<size_t>(i)].name == n) return i;
  return -1;
}

}  // namespace identify
