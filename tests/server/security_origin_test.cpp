// Origin parsing (RFC 6454 serialisation) and the WebSocket Origin policy.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "server/security/origin.hpp"

namespace safenav::security {
namespace {

using ::testing::HasSubstr;

TEST(ParseOrigin, NormalisesSchemeHostAndDefaultPorts) {
  EXPECT_EQ(parse_origin("http://localhost:8080"), (Origin{"http", "localhost", 8080}));
  EXPECT_EQ(parse_origin("HTTP://LocalHost:8080"), (Origin{"http", "localhost", 8080}));
  EXPECT_EQ(parse_origin("http://robot.example"), (Origin{"http", "robot.example", 80}));
  EXPECT_EQ(parse_origin("https://robot.example"), (Origin{"https", "robot.example", 443}));
  EXPECT_EQ(parse_origin("http://[::1]:8080"), (Origin{"http", "[::1]", 8080}));
  EXPECT_EQ(parse_origin("http://[0:0:0:0:0:0:0:1]:8080"), (Origin{"http", "[::1]", 8080}));
  EXPECT_EQ(parse_origin("http://10.0.0.5:8080/"), (Origin{"http", "10.0.0.5", 8080}));
}

TEST(ParseOrigin, RejectsWhatIsNotAnHttpOrigin) {
  for (const char* bad :
       {"null", "", "localhost:8080", "file://", "ws://localhost:8080", "http://", "http://:80",
        "http://user@host:80", "http://host:80/path", "http://host:0", "http://host:65536",
        "http://host:80x", "http://host:", "http://[::1", "http://[zz]:80", "http://ho st:80",
        "http://host:-1", "javascript://x"}) {
    EXPECT_FALSE(parse_origin(bad)) << bad;
  }
}

TEST(OriginPolicy, DefaultsAllowTheServersOwnPagesOnly) {
  const auto policy = OriginPolicy::defaults_for("127.0.0.1", 8080, false);
  for (const char* ok : {"http://localhost:8080", "http://127.0.0.1:8080", "http://[::1]:8080",
                         "http://LOCALHOST:8080"}) {
    EXPECT_TRUE(policy.allows(ok)) << ok;
  }
  for (const char* bad :
       {"http://localhost:8081", "https://localhost:8080", "http://evil.example:8080",
        "http://127.0.0.1.evil.example:8080", "http://localhost", "null", "garbage"}) {
    EXPECT_FALSE(policy.allows(bad)) << bad;
  }
}

TEST(OriginPolicy, MissingOriginIsANonBrowserClientAndAllowedByDefault) {
  EXPECT_TRUE(OriginPolicy::defaults_for("127.0.0.1", 8080, false).allows(std::nullopt));
  EXPECT_FALSE(OriginPolicy({"http://localhost:8080"}, false).allows(std::nullopt));
}

TEST(OriginPolicy, SpecificListenAddressAndTlsScheme) {
  const auto policy = OriginPolicy::defaults_for("192.168.1.10", 8443, true);
  EXPECT_TRUE(policy.allows("https://192.168.1.10:8443"));
  EXPECT_TRUE(policy.allows("https://localhost:8443"));
  EXPECT_FALSE(policy.allows("http://192.168.1.10:8443"));
  EXPECT_FALSE(policy.allows("https://192.168.1.11:8443"));
  const auto v6 = OriginPolicy::defaults_for("fd00::5", 8080, false);
  EXPECT_TRUE(v6.allows("http://[fd00::5]:8080"));
}

TEST(OriginPolicy, WildcardListenAllowsThisMachinesNames) {
  const auto policy = OriginPolicy::defaults_for("0.0.0.0", 8080, false);
  EXPECT_TRUE(policy.allows("http://127.0.0.1:8080"));  // lo is always up
  char name[256] = {};
  ASSERT_EQ(gethostname(name, sizeof name - 1), 0);
  if (parse_origin(std::string("http://") + name + ":8080")) {
    EXPECT_TRUE(policy.allows(std::string("http://") + name + ":8080")) << name;
  }
  EXPECT_FALSE(policy.allows("http://evil.example:8080"));
}

TEST(OriginPolicy, ExtraEntriesAndStar) {
  const auto policy =
      OriginPolicy::defaults_for("127.0.0.1", 8080, false, {"https://ops.example.org"});
  EXPECT_TRUE(policy.allows("https://ops.example.org"));
  EXPECT_TRUE(policy.allows("https://ops.example.org:443"));
  EXPECT_FALSE(policy.allows("http://ops.example.org"));
  EXPECT_TRUE(OriginPolicy({"*"}).allows("http://anything.example:1"));
  EXPECT_THAT(OriginPolicy({"*"}).describe(), ::testing::ElementsAre("*"));
}

TEST(OriginPolicy, InvalidEntriesAndPortZeroAreConfigurationErrors) {
  try {
    OriginPolicy({"localhost:8080"});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("allowed origin 'localhost:8080' is invalid"));
  }
  try {
    OriginPolicy::defaults_for("127.0.0.1", 0, false);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("port = 0 is invalid"));
  }
}

// Issue #16 (defect 2): a 253-character host did not fit the handshake's 256-byte buffer and
// the server passed "no Origin", which is allowed. A header that cannot be read is refused.
TEST(OriginPolicy, AnUnreadableOriginIsRefusedNeverTakenAsAbsent) {
  const auto policy = OriginPolicy::defaults_for("127.0.0.1", 8080, false);
  EXPECT_TRUE(policy.allows(HeaderField::absent()));
  EXPECT_FALSE(policy.allows(HeaderField::unreadable()));
  EXPECT_TRUE(policy.allows(HeaderField::of("http://127.0.0.1:8080")));
  const std::string long_host = std::string(240, 'a') + ".evil.example";  // 253 characters
  EXPECT_FALSE(policy.allows(HeaderField::of("http://" + long_host + ":8080")));
}

// Issue #16 (defect 3): the Host check is the DNS-rebinding defence (a rebinding page reaches
// 127.0.0.1 under the attacker's name, and the browser sends that name as Host).
TEST(OriginPolicy, HostMustNameThisServer) {
  const auto policy =
      OriginPolicy::defaults_for("127.0.0.1", 8080, false, {"https://ops.example.org"});
  for (const char* ok : {"127.0.0.1:8080", "localhost:8080", "LOCALHOST:8080", "[::1]:8080",
                         "ops.example.org", "ops.example.org:443"}) {
    EXPECT_TRUE(policy.allows_host(HeaderField::of(ok))) << ok;
  }
  for (const char* bad :
       {"evil.example:8080", "127.0.0.1:8081", "127.0.0.1", "localhost", "ops.example.org:8080", "",
        "127.0.0.1:8080/x", "a@127.0.0.1:8080", "127.0.0.1:8080, evil.example", "::1:8080"}) {
    EXPECT_FALSE(policy.allows_host(HeaderField::of(bad))) << bad;
  }
  EXPECT_TRUE(policy.allows_host(HeaderField::absent()));  // HTTP/1.0 tools; browsers send one
  EXPECT_FALSE(policy.allows_host(HeaderField::unreadable()));
  EXPECT_TRUE(OriginPolicy({"*"}).allows_host(HeaderField::of("anything.example:1")));
}

}  // namespace
}  // namespace safenav::security
