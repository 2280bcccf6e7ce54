/* Test stub (declarations only) for the firmware's app_channel.h. */
#ifndef SKYDUEL_STUB_APP_CHANNEL_H
#define SKYDUEL_STUB_APP_CHANNEL_H
#include <stddef.h>
#define APPCHANNEL_WAIT_FOREVER (-1)
#define APPCHANNEL_MTU (30)
size_t appchannelReceiveDataPacket(void *buffer, size_t max_length, int timeout_ms);
void appchannelSendDataPacketBlock(void *data, size_t length);
#endif
