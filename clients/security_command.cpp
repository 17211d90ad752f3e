// security_command.cpp: `augur security init DIR`: a complete DDS Security profile (CAs, role
// identities, signed governance and permissions, one Cyclone config per role) made with openssl.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "augur/core/error.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/topics.hpp"
#include "commands.hpp"

namespace augur::cli {
namespace {

namespace fs = std::filesystem;

/// What one role may publish and subscribe to (docs/security.md, "Roles").
struct Role {
  const char* name;
  const char* purpose;
  std::vector<const char*> publish;
  std::vector<const char*> subscribe;
};

std::vector<const char*> every_topic() {
  return {dds::kTracksTopic,
          dds::kObservationsTopic,
          dds::kLikelihoodsTopic,
          dds::kLikelihoodArraysTopic,
          dds::kModelsTopic,
          dds::kStatusTopic,
          dds::kControlRequestTopic,
          dds::kControlReplyTopic,
          dds::kControlAdminRequestTopic,
          dds::kControlServiceRequestTopic,
          dds::kControlServiceReplyTopic,
          dds::kScanTopic,
          dds::kGroundTruthTopic,
          dds::kDetectionsTopic,
          dds::kTruthTopic};
}

std::vector<Role> augur_roles() {
  return {
      {"augurd",
       "the daemon: reads input and requests, writes what it computes",
       {dds::kLikelihoodsTopic, dds::kLikelihoodArraysTopic, dds::kDetectionsTopic,
        dds::kModelsTopic, dds::kStatusTopic, dds::kControlReplyTopic,
        dds::kControlServiceReplyTopic, dds::kShardHeartbeatTopics},
       {dds::kTracksTopic, dds::kObservationsTopic, dds::kControlRequestTopic,
        dds::kControlAdminRequestTopic, dds::kControlServiceRequestTopic,
        dds::kShardHeartbeatTopics, dds::kStatusTopic}},
      {"tracker",
       "a tracker or augur-sim: publishes tracks and observations (and the sensor streams)",
       {dds::kTracksTopic, dds::kObservationsTopic, dds::kScanTopic, dds::kGroundTruthTopic,
        dds::kTruthTopic},
       {}},
      {"viewer",
       "reads likelihoods, models and status; sends read-only requests",
       {dds::kControlRequestTopic},
       {dds::kLikelihoodsTopic, dds::kLikelihoodArraysTopic, dds::kDetectionsTopic,
        dds::kModelsTopic, dds::kStatusTopic, dds::kControlReplyTopic, dds::kGroundTruthTopic,
        dds::kTruthTopic}},
      {"admin", "everything, including state-changing requests (reset, also as the ROS 2 service)",
       every_topic(), every_topic()},
  };
}

struct InitArgs {
  std::string dir;
  int days = 3650;
  bool force = false;
  std::string protection = "layered";  ///< "layered" or "message": see governance_xml()
};

[[noreturn]] void fail(const std::string& id, const std::string& where, const std::string& what) {
  throw Error(id, where, "security init", what);
}

/// Runs openssl with `args` (no shell); throws [augur.security.102] with openssl's own message.
void openssl(const std::vector<std::string>& args, const std::string& dir) {
  int output[2];
  if (pipe(output) != 0)
    fail("augur.security.101", dir, std::string("pipe: ") + std::strerror(errno));
  const pid_t child = fork();
  if (child < 0) fail("augur.security.101", dir, std::string("fork: ") + std::strerror(errno));
  if (child == 0) {
    dup2(output[1], STDOUT_FILENO);
    dup2(output[1], STDERR_FILENO);
    close(output[0]);
    close(output[1]);
    const int null_in = open("/dev/null", O_RDONLY);
    if (null_in >= 0) dup2(null_in, STDIN_FILENO);
    std::vector<char*> argv;
    std::string program = "openssl";
    argv.push_back(program.data());
    std::vector<std::string> copies(args);
    for (std::string& arg : copies) argv.push_back(arg.data());
    argv.push_back(nullptr);
    execvp("openssl", argv.data());
    _exit(127);
  }
  close(output[1]);
  std::string text;
  std::array<char, 4096> buffer{};
  ssize_t got = 0;
  while ((got = read(output[0], buffer.data(), buffer.size())) > 0) text.append(buffer.data(), got);
  close(output[0]);
  int status = 0;
  waitpid(child, &status, 0);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (code == 127) {
    fail("augur.security.101", dir, "cannot run openssl (install the Debian package \"openssl\")");
  }
  if (code != 0) {
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    fail("augur.security.102", dir,
         "openssl " + args.front() + " failed (exit " + std::to_string(code) + "): " + text);
  }
}

/// openssl's output for `args` (used for the RFC 2253 subject of a certificate).
std::string openssl_output(const std::vector<std::string>& args, const std::string& dir,
                           const std::string& out_file) {
  std::vector<std::string> with_out(args);
  with_out.push_back("-out");
  with_out.push_back(out_file);
  openssl(with_out, dir);
  std::ifstream in(out_file);
  std::string line;
  std::getline(in, line);
  fs::remove(out_file);
  return line;
}

void write_text(const fs::path& path, const std::string& text, fs::perms mode) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) fail("augur.security.104", path.string(), "cannot write the file");
  fs::permissions(path, mode);
}

std::string utc_time(std::chrono::system_clock::time_point when) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(when);
  std::tm parts{};
  gmtime_r(&seconds, &parts);
  std::array<char, 32> text{};
  std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%S", &parts);
  return text.data();
}

/// Makes an EC P-256 key and a certificate for `subject`: self-signed (a CA) when `issuer` is
/// empty, else signed by `issuer` (DIR/ca/<issuer>.key and DIR/<issuer>.pem).
void make_identity(const fs::path& dir, const fs::path& key, const fs::path& certificate,
                   const std::string& subject, const std::string& issuer, int days) {
  const std::string where = dir.string();
  openssl(
      {"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out", key.string()},
      where);
  fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
  if (issuer.empty()) {
    openssl({"req", "-x509", "-new", "-sha256", "-key", key.string(), "-subj", subject, "-days",
             std::to_string(days), "-out", certificate.string()},
            where);
  } else {
    const fs::path request = certificate.string() + ".csr";
    openssl({"req", "-new", "-sha256", "-key", key.string(), "-subj", subject, "-out",
             request.string()},
            where);
    openssl(
        {"x509", "-req", "-sha256", "-in", request.string(), "-CA",
         (dir / (issuer + ".pem")).string(), "-CAkey", (dir / "ca" / (issuer + ".key")).string(),
         "-CAserial", (dir / "ca" / (issuer + ".srl")).string(), "-CAcreateserial", "-days",
         std::to_string(days), "-out", certificate.string()},
        where);
    fs::remove(request);
  }
  fs::permissions(certificate, fs::perms::owner_read | fs::perms::owner_write |
                                   fs::perms::group_read | fs::perms::others_read);
}

/// Signs `document` with the permissions CA into `signed_document` (S/MIME, as Cyclone reads it).
void sign(const fs::path& dir, const fs::path& document, const fs::path& signed_document) {
  openssl({"smime", "-sign", "-text", "-in", document.string(), "-out", signed_document.string(),
           "-signer", (dir / "permissions_ca.pem").string(), "-inkey",
           (dir / "ca" / "permissions_ca.key").string()},
          dir.string());
}

constexpr const char* kDomainRange =
    "<domains><id_range><min>0</min><max>230</max></id_range></domains>";

/// Governance: no unauthenticated participants; discovery, liveliness and RTPS messages
/// encrypted; reading and writing every topic needs a permission. `protection` "layered" also
/// encrypts each topic's submessages and each sample's data with the writer's own key (three
/// layers per sample); "message" encrypts each RTPS message once, which protects the
/// submessages and data inside it with the sending participant's key (docs/security.md,
/// "Protection").
std::string governance_xml(const std::string& protection) {
  const char* topic_kind = protection == "message" ? "NONE" : "ENCRYPT";
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- governance.xml: Augur's DDS Security domain rules, made by `augur security init`. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )") +
         kDomainRange + R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>)" +
         topic_kind + R"(</metadata_protection_kind>
          <data_protection_kind>)" +
         topic_kind + R"(</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string topic_list(const char* element, const std::vector<const char*>& topics) {
  if (topics.empty()) return "";
  std::string xml = std::string("        <") + element + "><topics>";
  for (const char* topic : topics) xml += std::string("<topic>") + topic + "</topic>";
  return xml + "</topics></" + element + ">\n";
}

std::string permissions_xml(const Role& role, const std::string& subject,
                            const std::string& not_before, const std::string& not_after) {
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- permissions.xml: what the role ")") +
         role.name + R"(" may do (augur security init): )" + role.purpose + R"(. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" +
         role.name + R"(">
      <subject_name>)" +
         subject + R"(</subject_name>
      <validity><not_before>)" +
         not_before + "</not_before><not_after>" + not_after +
         R"(</not_after></validity>
      <allow_rule>
        )" +
         kDomainRange + "\n" + topic_list("publish", role.publish) +
         topic_list("subscribe", role.subscribe) + R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

/// The role's complete Cyclone config: Augur's loopback-only default plus the Security section.
std::string role_config_xml(const fs::path& dir, const std::string& role) {
  const auto file = [&](const fs::path& path) { return "file:" + path.string(); };
  const std::string security = R"(    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>)" + file(dir / "identity_ca.pem") +
                               R"(</IdentityCA>
        <IdentityCertificate>)" +
                               file(dir / role / "identity.pem") + R"(</IdentityCertificate>
        <PrivateKey>)" + file(dir / role / "identity.key") +
                               R"(</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>)" + file(dir / "permissions_ca.pem") +
                               R"(</PermissionsCA>
        <Governance>)" + file(dir / "governance.p7s") +
                               R"(</Governance>
        <Permissions>)" + file(dir / role / "permissions.p7s") +
                               R"(</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>)";
  std::string xml = dds::dds_config_xml("");
  const std::size_t end = xml.rfind("</Domain>");
  if (end == std::string::npos)
    fail("augur.security.104", role, "the built-in DDS config has no </Domain>");
  xml.replace(end, std::string("</Domain>").size(), security.substr(2));
  const std::size_t header = xml.find("<CycloneDDS");
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- cyclonedds.xml: the Cyclone DDS config "
         "of role \"" +
         role + "\" (augur security init): Augur's loopback-only config with DDS Security. -->\n" +
         xml.substr(header);
}

void run_init(const InitArgs& args) {
  const fs::path dir = fs::absolute(args.dir).lexically_normal();
  const std::string where = dir.string();
  if (args.days < 1) fail("augur.security.103", where, "--days must be at least 1");
  if (fs::exists(dir) && !fs::is_empty(dir) && !args.force) {
    fail("augur.security.103", where,
         "the directory exists and is not empty (pass --force to replace the profile in it)");
  }
  std::error_code error;
  fs::create_directories(dir / "ca", error);
  if (error) fail("augur.security.104", where, "cannot create the directory: " + error.message());
  fs::permissions(dir / "ca", fs::perms::owner_all);

  make_identity(dir, dir / "ca" / "identity_ca.key", dir / "identity_ca.pem",
                "/O=Augur/CN=Augur Identity CA", "", args.days);
  make_identity(dir, dir / "ca" / "permissions_ca.key", dir / "permissions_ca.pem",
                "/O=Augur/CN=Augur Permissions CA", "", args.days);
  const fs::perms public_file = fs::perms::owner_read | fs::perms::owner_write |
                                fs::perms::group_read | fs::perms::others_read;
  write_text(dir / "governance.xml", governance_xml(args.protection), public_file);
  sign(dir, dir / "governance.xml", dir / "governance.p7s");

  const auto now = std::chrono::system_clock::now();
  const std::string not_before = utc_time(now - std::chrono::hours(1));
  const std::string not_after = utc_time(now + std::chrono::hours(24) * args.days);
  for (const Role& role : augur_roles()) {
    const fs::path role_dir = dir / role.name;
    fs::create_directories(role_dir, error);
    if (error)
      fail("augur.security.104", role_dir.string(),
           "cannot create the directory: " + error.message());
    make_identity(dir, role_dir / "identity.key", role_dir / "identity.pem",
                  std::string("/O=Augur/CN=") + role.name, "identity_ca", args.days);
    // The subject exactly as the access-control plugin compares it (RFC 2253).
    std::string subject = openssl_output({"x509", "-noout", "-subject", "-nameopt", "RFC2253",
                                          "-in", (role_dir / "identity.pem").string()},
                                         where, (role_dir / "subject.txt").string());
    if (subject.rfind("subject=", 0) == 0) subject = subject.substr(8);
    write_text(role_dir / "permissions.xml", permissions_xml(role, subject, not_before, not_after),
               public_file);
    sign(dir, role_dir / "permissions.xml", role_dir / "permissions.p7s");
    write_text(role_dir / "cyclonedds.xml", role_config_xml(dir, role.name), public_file);
    std::cout << (role_dir / "cyclonedds.xml").string() << "\n";
  }
  std::cerr << "augur: DDS Security profile in " << where
            << " (roles augurd, tracker, viewer, admin); run\n"
            << "  augurd --dds-config " << (dir / "augurd" / "cyclonedds.xml").string() << " ...\n"
            << "  augur-sim --dds-config " << (dir / "tracker" / "cyclonedds.xml").string()
            << " ...\n"
            << "  augur watch --dds-config " << (dir / "viewer" / "cyclonedds.xml").string() << "\n"
            << "Keep " << (dir / "ca").string()
            << " (the CA keys) off the robot; see docs/security.md.\n";
}

}  // namespace

void register_security_commands(CLI::App& app) {
  auto* security = app.add_subcommand("security",
                                      "DDS Security: make the certificates and signed "
                                      "permissions that lock augurd's DDS down to its roles.");
  security->require_subcommand(1);
  auto* init = security->add_subcommand(
      "init",
      "Make a complete DDS Security profile in DIR with openssl: two CAs, an identity for "
      "each role (augurd, tracker, viewer, admin), signed governance and permissions, and "
      "DIR/ROLE/cyclonedds.xml for each role.");
  auto args = std::make_shared<InitArgs>();
  init->add_option("DIR", args->dir, "profile directory (created; must be empty unless --force)")
      ->required();
  init->add_option("--days", args->days, "validity of certificates and permissions, in days")
      ->capture_default_str();
  init->add_flag("--force", args->force, "write into a non-empty DIR, replacing the profile");
  init->add_option("--protection", args->protection,
                   "layered: each sample's data, each submessage and each RTPS message encrypted; "
                   "message: each RTPS message encrypted once (faster; docs/security.md)")
      ->check(CLI::IsMember({"layered", "message"}))
      ->capture_default_str();
  init->footer(
      "Roles: tracker publishes tracks and observations; viewer reads likelihoods, models and\n"
      "status and sends read-only requests; admin may also reset agents; augurd gets what it\n"
      "needs. Unauthenticated participants are refused; discovery and data are encrypted.\n"
      "Example:\n"
      "  augur security init /etc/augur/dds\n"
      "  augurd --models /var/lib/augur/models --dds-config /etc/augur/dds/augurd/cyclonedds.xml\n"
      "  augur reset 7 --dds-config /etc/augur/dds/admin/cyclonedds.xml\n"
      "Prints the path of each role's cyclonedds.xml, one per line.");
  init->callback([args] { run_init(*args); });
}

}  // namespace augur::cli
