// GvcpClient against the demo camera's real GVCP server on loopback: register reads answered,
// writes acknowledged, a camera that is gone not answering within the timeout, bad addresses named.
#include <gtest/gtest.h>

#include <chrono>

#include "capture/aravis/DemoCamera.h"
#include "capture/aravis/GvcpClient.h"
#include "support/GigeFakes.h"

using namespace flame::capture;

TEST(GvcpClient, AddressesThatAreNotIpv4AreNamed) {
  EXPECT_TRUE(GvcpClient::isIpv4("192.168.1.20"));
  EXPECT_TRUE(GvcpClient::isIpv4("127.0.0.1"));
  for (const char* text : {"", "Fake_1", "Aravis-Fake-GV01", "192.168.1", "192.168.1.256", "::1", "00:11:22:33:44:55"})
    EXPECT_FALSE(GvcpClient::isIpv4(text)) << text;
  auto bad = GvcpClient::open("cam-1");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error(), "cam-1: not an IPv4 address (a GigE Vision camera's GVCP client needs one)");
}

TEST(GvcpClient, ACameraAnswersReadsAndWritesAndOneThatIsGoneDoesNotWithinTheTimeout) {
  flame::test::LoopbackLock lock;
  DemoOptions options;
  options.generate = true;
  options.width = 64;
  options.height = 64;
  auto camera = DemoCamera::start(options);
  ASSERT_TRUE(camera.ok()) << camera.error();
  auto client = GvcpClient::open((*camera)->address(), 300);
  ASSERT_TRUE(client.ok()) << client.error();
  // Nobody controls it: the control channel privilege register reads 0.
  EXPECT_EQ(client->read(GvcpClient::kControlChannelPrivilege), 0u);
  EXPECT_TRUE(client->answered());
  // Taking control is acknowledged and reads back; letting go too.
  EXPECT_TRUE(client->write(GvcpClient::kControlChannelPrivilege, 2));
  EXPECT_EQ(client->read(GvcpClient::kControlChannelPrivilege), 2u);
  EXPECT_TRUE(client->write(GvcpClient::kControlChannelPrivilege, 0));
  camera->reset();  // the camera is gone: nothing answers on its port
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(client->read(GvcpClient::kControlChannelPrivilege).has_value());
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(client->answered());
  EXPECT_GE(waited, 0.25) << "gave up before its timeout";
  EXPECT_LT(waited, 5.0) << "waited far past its timeout";
}
