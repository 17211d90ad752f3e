// ros2_msgs_match_idl_test.cpp: schemas/ros2/augur_msgs/msg/*.msg and schemas/augur.idl agree field by field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Fields = std::vector<std::pair<std::string, std::string>>;  // (type, name) in .msg spelling

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string strip_comments(const std::string& text, const std::string& marker) {
  std::stringstream in(text), out;
  std::string line;
  while (std::getline(in, line)) out << line.substr(0, line.find(marker)) << "\n";
  return out.str();
}

/// The IDL type of a field as a ROS .msg type (written out: the mapping of the ROS 2 IDL spec).
std::string msg_type(std::string idl) {
  static const std::map<std::string, std::string> primitives = {
      {"double", "float64"}, {"float", "float32"},  {"boolean", "bool"},  {"string", "string"},
      {"int32", "int32"},    {"uint32", "uint32"},  {"int64", "int64"},   {"uint64", "uint64"},
      {"octet", "uint8"},    {"uint8", "uint8"},    {"int8", "int8"},     {"uint16", "uint16"},
      {"int16", "int16"}};
  static const std::map<std::string, std::string> qualified = {
      {"std_msgs::msg::dds_::Header_", "std_msgs/Header"},
      {"builtin_interfaces::msg::dds_::Time_", "builtin_interfaces/Time"}};
  if (primitives.count(idl) > 0) return primitives.at(idl);
  if (qualified.count(idl) > 0) return qualified.at(idl);
  if (!idl.empty() && idl.back() == '_') return idl.substr(0, idl.size() - 1);  // Track_ -> Track
  return "?" + idl;
}

/// The structs of module augur_msgs::<kind>::dds_ ("msg" or "srv") in the IDL, as .msg fields.
std::map<std::string, Fields> idl_structs(const std::string& idl_text,
                                          const std::string& kind = "msg") {
  const std::string text = strip_comments(idl_text, "//");
  const std::regex module_re("module\\s+augur_msgs\\s*\\{\\s*module\\s+" + kind + "\\s*\\{");
  std::smatch module;
  EXPECT_TRUE(std::regex_search(text, module, module_re)) << "no module augur_msgs::" << kind;
  const auto module_start = static_cast<std::size_t>(module.position(0));
  const auto module_end = text.find("}; }; };", module_start);
  const std::string body = text.substr(module_start, module_end - module_start);
  std::map<std::string, Fields> structs;
  const std::regex struct_re(R"(@final\s+struct\s+(\w+)_\s*\{([^}]*)\})");
  const std::regex field_re(R"(^\s*(sequence<\s*([\w:]+)\s*>|[\w:]+)\s+(\w+)(\[(\d+)\])?\s*;)");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), struct_re); it != std::sregex_iterator(); ++it) {
    Fields fields;
    std::stringstream lines((*it)[2].str());
    std::string line;
    while (std::getline(lines, line)) {
      std::smatch match;
      if (!std::regex_search(line, match, field_re)) continue;
      std::string type = match[2].matched ? msg_type(match[2].str()) + "[]" : msg_type(match[1].str());
      if (match[5].matched) type += "[" + match[5].str() + "]";
      fields.emplace_back(type, match[3].str());
    }
    structs[(*it)[1].str()] = fields;
  }
  return structs;
}

Fields msg_fields(const std::string& msg_text) {
  Fields fields;
  std::stringstream lines(strip_comments(msg_text, "#"));
  std::string line;
  const std::regex field_re(R"(^\s*([\w/]+(\[\d*\])?)\s+(\w+)\s*$)");
  while (std::getline(lines, line)) {
    std::smatch match;
    if (std::regex_search(line, match, field_re)) fields.emplace_back(match[1].str(), match[3].str());
  }
  return fields;
}

// Every augur_msgs struct of the IDL has a .msg file with the same fields, types and order,
// and every .msg file has its struct: a ROS 2 node and augurd read the same bytes.
TEST(Ros2Messages, MsgFilesMatchTheIdlFieldByField) {
  const fs::path root = AUGUR_SOURCE_DIR;
  const auto structs = idl_structs(read_file(root / "schemas/augur.idl"));
  ASSERT_GE(structs.size(), 13u);
  const fs::path msg_dir = root / "schemas/ros2/augur_msgs/msg";
  std::size_t msg_files = 0;
  for (const auto& entry : fs::directory_iterator(msg_dir)) {
    if (entry.path().extension() != ".msg") continue;
    ++msg_files;
    const std::string name = entry.path().stem().string();
    ASSERT_EQ(structs.count(name), 1u) << name << ".msg has no struct " << name << "_ in augur.idl";
    EXPECT_EQ(msg_fields(read_file(entry.path())), structs.at(name)) << name;
  }
  EXPECT_EQ(msg_files, structs.size()) << "a struct of augur.idl has no .msg file";
  const std::string cmake = read_file(root / "schemas/ros2/augur_msgs/CMakeLists.txt");
  for (const auto& [name, fields] : structs) {
    EXPECT_NE(cmake.find("\"msg/" + name + ".msg\""), std::string::npos) << name << " missing from CMakeLists.txt";
  }
}

/// A .srv file's request and response fields (the two sides of "---").
std::pair<Fields, Fields> srv_fields(const std::string& srv_text) {
  const auto separator = srv_text.find("\n---");
  EXPECT_NE(separator, std::string::npos);
  return {msg_fields(srv_text.substr(0, separator)), msg_fields(srv_text.substr(separator + 4))};
}

// Every .srv file of the package has its Name_Request_ and Name_Response_ in module
// augur_msgs::srv::dds_, each opening with rmw_cyclonedds's header (uint64 client id, int64
// sequence number) and then the .srv's fields in order: the bytes a ROS 2 service call puts
// on the wire through rmw_cyclonedds.
TEST(Ros2Messages, SrvFilesMatchTheIdlBehindTheRmwCycloneddsHeader) {
  const fs::path root = AUGUR_SOURCE_DIR;
  const auto structs = idl_structs(read_file(root / "schemas/augur.idl"), "srv");
  const Fields header{{"uint64", "client_guid"}, {"int64", "sequence_number"}};
  const std::string cmake = read_file(root / "schemas/ros2/augur_msgs/CMakeLists.txt");
  std::size_t srv_files = 0;
  for (const auto& entry : fs::directory_iterator(root / "schemas/ros2/augur_msgs/srv")) {
    if (entry.path().extension() != ".srv") continue;
    ++srv_files;
    const std::string name = entry.path().stem().string();
    const auto [request, response] = srv_fields(read_file(entry.path()));
    for (const auto& [side, fields] :
         {std::pair{name + "_Request", request}, std::pair{name + "_Response", response}}) {
      ASSERT_EQ(structs.count(side), 1u) << side << "_ missing from module augur_msgs::srv::dds_";
      Fields expected = header;
      expected.insert(expected.end(), fields.begin(), fields.end());
      EXPECT_EQ(structs.at(side), expected) << side;
    }
    EXPECT_NE(cmake.find("\"srv/" + name + ".srv\""), std::string::npos)
        << name << " missing from CMakeLists.txt";
  }
  EXPECT_EQ(srv_files, 1u);
  EXPECT_EQ(structs.size(), 2 * srv_files) << "a struct of augur_msgs::srv has no .srv file";
}

// The IDL keeps every type @final (XCDR1, readable by Fast DDS and ROS 2) and keyless.
TEST(Ros2Messages, IdlTypesAreFinalAndKeyless) {
  const std::string idl = strip_comments(read_file(fs::path(AUGUR_SOURCE_DIR) / "schemas/augur.idl"), "//");
  EXPECT_EQ(idl.find("@key"), std::string::npos);
  EXPECT_EQ(idl.find("@appendable"), std::string::npos);
  EXPECT_EQ(idl.find("@mutable"), std::string::npos);
  EXPECT_EQ(idl.find("@optional"), std::string::npos);
  const std::regex any_struct(R"((@final\s+)?struct\s+\w+)");
  for (auto it = std::sregex_iterator(idl.begin(), idl.end(), any_struct); it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE((*it)[1].matched) << it->str() << " is not @final";
  }
}

}  // namespace
