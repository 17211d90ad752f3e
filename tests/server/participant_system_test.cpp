// participant_system_test.cpp: Participants of one process share their DDS domain: deleting the
// one that created it leaves the others working (domain 147).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

// The first Participant created the domain; after it is gone, a second one still makes topics
// and a writer that a third one's reader matches.
TEST(ParticipantSystem, DeletingTheFirstParticipantKeepsTheOthers) {
  auto first = std::make_unique<dds::Participant>(147, "");
  const dds::Participant second(147, "");
  first.reset();
  const dds::Participant third(147, "");
  const dds::Qos qos = dds::control_qos();
  const dds_entity_t writer = dds_create_writer(
      second.handle(),
      second.topic(&augur_msgs_msg_dds__ControlRequest__desc, dds::kControlRequestTopic), qos.get(),
      nullptr);
  ASSERT_GT(writer, 0) << dds_strretcode(writer);
  const dds_entity_t reader = dds_create_reader(
      third.handle(),
      third.topic(&augur_msgs_msg_dds__ControlRequest__desc, dds::kControlRequestTopic), qos.get(),
      nullptr);
  ASSERT_GT(reader, 0) << dds_strretcode(reader);
  EXPECT_TRUE(eventually([&] {
    dds_publication_matched_status_t matched{};
    return dds_get_publication_matched_status(writer, &matched) == DDS_RETCODE_OK &&
           matched.current_count == 1;
  }));
}

// One process cannot use one domain with two configs (Cyclone keeps one per domain): a clear error.
TEST(ParticipantSystem, SecondConfigForAnOpenDomainIsAnError) {
  TempDir dir;
  write_file(dir.file("other.xml"),
             "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"/></CycloneDDS>");
  const dds::Participant open(147, "");
  try {
    dds::Participant other(147, dir.file("other.xml"));
    FAIL() << "a second config was accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.id(), "augur.dds.104");
    EXPECT_THAT(error.what(),
                HasSubstr("this process already uses the domain with another DDS config"));
  }
}

}  // namespace
}  // namespace augur::test
