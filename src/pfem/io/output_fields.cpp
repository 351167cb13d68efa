#include "pfem/io/output_fields.hpp"

namespace pfem {

namespace {

template <class List>
std::vector<std::string> names_of(const List& list) {
  std::vector<std::string> out;
  for (const auto& item : list) out.push_back(item.name);
  return out;
}

}  // namespace

std::string group_in_region_column(const std::string& group, const std::string& region) {
  return group + "_in_" + region;
}

std::string others_in_region_column(const std::string& region) {
  return group_in_region_column(kOthersGroupName, region);
}

std::vector<std::string> history_column_names() { return names_of(kHistoryColumns); }
std::vector<std::string> summary_run_keys() { return names_of(kSummaryRunKeys); }
std::vector<std::string> sweep_run_columns() { return names_of(kSweepRunColumns); }

std::vector<std::string> probe_quantities() {
  std::vector<std::string> out;
  for (const NodalQuantity& q : kNodalQuantities)
    if (q.probe) out.push_back(q.name);
  return out;
}

std::vector<std::string> vtu_scalar_fields() {
  std::vector<std::string> out;
  for (const NodalQuantity& q : kNodalQuantities)
    if (q.vtu) out.push_back(q.name);
  return out;
}

std::vector<std::string> png_fields() {
  std::vector<std::string> out = names_of(kNodalQuantities);
  out.push_back(kGroupField.name);
  return out;
}

}  // namespace pfem
