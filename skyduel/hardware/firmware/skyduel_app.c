/*
 * skyduel onboard app for the Crazyflie (out-of-tree app, layout of crazyflie-firmware examples/).
 *
 * Flies an exported skyduel policy on the vehicle at 50 Hz. The ground (skyduel fly --onboard) sends the
 * opponent's world position and velocity on the app channel (CRTP port 13 channel 2, payload up to
 * APPCHANNEL_MTU = 30 bytes: crazyflie-firmware src/modules/interface/app_channel.h); the app builds the
 * observation from the onboard state estimate (log variables stateEstimate.*, gyro.*), runs the policy and
 * sends body-rate setpoints through the commander (commanderSetSetpoint with mode.roll/pitch/yaw =
 * modeVelocity, the rate mode of the generic commander's manual setpoint: crazyflie-firmware
 * src/modules/src/crtp_commander_generic.c).
 *
 * Safety (the same rules as skyduel.hardware.sim_onboard, which runs this logic in the simulated firmware):
 *   engage flag cleared          -> commanderRelaxPriority(): the high-level commander flies again
 *   opponent data older than     -> hover in place (high-level go-to) for SKYDUEL_HOLD_S, then land
 *   SKYDUEL_STALE_MS, soft fence,
 *   battery low
 *   hard fence                   -> high-level stop (motors off)
 * Once in the safe state the app does not re-engage until the Crazyflie restarts.
 *
 * Not compiled against the firmware in skyduel's tests (only against declaration stubs); see
 * docs/how-to/onboard.md for what was and was not tested on a vehicle.
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "FreeRTOS.h"
#include "task.h"

#include "app.h"
#include "app_channel.h"
#include "commander.h"
#include "crtp_commander_high_level.h"
#include "debug.h"
#include "log.h"

#include "skyduel_app_config.h"
#include "skyduel_observation.h"
#include "skyduel_policy.h"

#define DEBUG_MODULE "SKYDUEL"
#define SKYDUEL_ENGAGE_FLAG 0x01
#define SKYDUEL_DEGREES (57.29577951308232f)

/* The app-channel packet (skyduel.hardware.crtp.OPPONENT_STATE_LAYOUT "<ffffffBB", 26 bytes, little
 * endian like the STM32): position[3] at byte 0, velocity[3] at byte 12, flags at 24, sequence at 25. */
#define SKYDUEL_PACKET_SIZE 26

typedef enum { PHASE_WAITING, PHASE_ENGAGED, PHASE_HOLDING, PHASE_LANDING, PHASE_STOPPED } SkyduelPhase;

typedef struct {
  logVarId_t position[3];
  logVarId_t velocity[3];
  logVarId_t quaternion[4];  /* w, x, y, z */
  logVarId_t gyro[3];        /* deg/s, body x forward, y left, z up */
  logVarId_t yaw;            /* deg */
  logVarId_t battery;        /* V */
} SkyduelLogIds;

static SkyduelLogIds ids;
static float opponentPosition[3];
static float opponentVelocity[3];
static bool engageRequested = false;
static uint32_t lastPacketMs = 0;
static bool anyPacket = false;
static SkyduelPhase phase = PHASE_WAITING;
static uint32_t phaseUntilMs = 0;
static setpoint_t setpoint;

static const float arenaLow[3] = SKYDUEL_ARENA_LOW;
static const float arenaHigh[3] = SKYDUEL_ARENA_HIGH;

static uint32_t nowMs(void)
{
  return (uint32_t)T2M(xTaskGetTickCount());
}

/* Returns false (and the app never engages) when a log variable is missing from this firmware. */
static bool findLogIds(void)
{
  const logVarId_t *all = (const logVarId_t *)&ids;
  size_t index;
  ids.position[0] = logGetVarId("stateEstimate", "x");
  ids.position[1] = logGetVarId("stateEstimate", "y");
  ids.position[2] = logGetVarId("stateEstimate", "z");
  ids.velocity[0] = logGetVarId("stateEstimate", "vx");
  ids.velocity[1] = logGetVarId("stateEstimate", "vy");
  ids.velocity[2] = logGetVarId("stateEstimate", "vz");
  ids.quaternion[0] = logGetVarId("stateEstimate", "qw");
  ids.quaternion[1] = logGetVarId("stateEstimate", "qx");
  ids.quaternion[2] = logGetVarId("stateEstimate", "qy");
  ids.quaternion[3] = logGetVarId("stateEstimate", "qz");
  ids.gyro[0] = logGetVarId("gyro", "x");
  ids.gyro[1] = logGetVarId("gyro", "y");
  ids.gyro[2] = logGetVarId("gyro", "z");
  ids.yaw = logGetVarId("stateEstimate", "yaw");
  ids.battery = logGetVarId("pm", "vbat");
  for (index = 0; index < sizeof(ids) / sizeof(logVarId_t); ++index) {
    if (!logVarIdIsValid(all[index])) {
      return false;
    }
  }
  return true;
}

static void readState(float position[3], float quaternion[4], float velocity[3], float omega[3])
{
  int index;
  for (index = 0; index < 3; ++index) {
    position[index] = logGetFloat(ids.position[index]);
    velocity[index] = logGetFloat(ids.velocity[index]);
    omega[index] = logGetFloat(ids.gyro[index]) / SKYDUEL_DEGREES;
  }
  for (index = 0; index < 4; ++index) {
    quaternion[index] = logGetFloat(ids.quaternion[index]);
  }
}

static void receivePackets(void)
{
  uint8_t packet[APPCHANNEL_MTU];
  size_t length;
  while ((length = appchannelReceiveDataPacket(packet, sizeof(packet), 0)) > 0) {
    if (length != SKYDUEL_PACKET_SIZE) {
      continue;  /* not ours: dropped, like a malformed packet in the simulated firmware */
    }
    memcpy(opponentPosition, packet, sizeof(opponentPosition));
    memcpy(opponentVelocity, packet + 12, sizeof(opponentVelocity));
    engageRequested = (packet[24] & SKYDUEL_ENGAGE_FLAG) != 0;
    lastPacketMs = nowMs();
    anyPacket = true;
  }
}

/* 0: inside; 1: outside the soft fence (look-ahead position); 2: outside the hard fence. */
static int fenceBreach(const float position[3], const float velocity[3])
{
  int axis;
  int breach = 0;
  for (axis = 0; axis < 3; ++axis) {
    const float floorLift = (axis == 2) ? 1.0f : 0.0f;
    const float hardLow = arenaLow[axis] - SKYDUEL_HARD_MARGIN
                          + floorLift * (SKYDUEL_HARD_MARGIN - SKYDUEL_FLOOR_MARGIN);
    const float softLow = arenaLow[axis] - SKYDUEL_SOFT_MARGIN
                          + floorLift * (SKYDUEL_SOFT_MARGIN - SKYDUEL_FLOOR_MARGIN);
    const float ahead = position[axis] + SKYDUEL_LOOKAHEAD_S * velocity[axis];
    if (position[axis] < hardLow || position[axis] > arenaHigh[axis] + SKYDUEL_HARD_MARGIN) {
      return 2;
    }
    if (ahead < softLow || ahead > arenaHigh[axis] + SKYDUEL_SOFT_MARGIN) {
      breach = 1;
    }
  }
  return breach;
}

static void enterHold(const float position[3], const char *reason)
{
  float target[3];
  int axis;
  for (axis = 0; axis < 3; ++axis) {
    const float low = arenaLow[axis] + (axis == 2 ? 0.3f : 0.2f);
    const float high = arenaHigh[axis] - 0.2f;
    target[axis] = position[axis] < low ? low : (position[axis] > high ? high : position[axis]);
  }
  commanderRelaxPriority();
  crtpCommanderHighLevelGoTo(target[0], target[1], target[2], logGetFloat(ids.yaw) / SKYDUEL_DEGREES,
                             SKYDUEL_HOLD_S, false);
  phase = PHASE_HOLDING;
  phaseUntilMs = nowMs() + (uint32_t)(SKYDUEL_HOLD_S * 1000.0f);
  DEBUG_PRINT("safe state (%s): hover, then land\n", reason);
}

static void sendRateSetpoint(const float rates[3], float thrustNewton)
{
  float command = thrustNewton / (4.0f * SKYDUEL_THRUST_MAX_PER_MOTOR) * 65535.0f;
  memset(&setpoint, 0, sizeof(setpoint));
  setpoint.mode.roll = modeVelocity;
  setpoint.mode.pitch = modeVelocity;
  setpoint.mode.yaw = modeVelocity;
  setpoint.attitudeRate.roll = rates[0] * SKYDUEL_DEGREES;
  setpoint.attitudeRate.pitch = -rates[1] * SKYDUEL_DEGREES;  /* the manual setpoint's sign (cflib) */
  setpoint.attitudeRate.yaw = rates[2] * SKYDUEL_DEGREES;
  setpoint.thrust = command < 0.0f ? 0.0f : (command > 65535.0f ? 65535.0f : command);
  commanderSetSetpoint(&setpoint, COMMANDER_PRIORITY_EXTRX);
}

static void engagedStep(uint32_t now)
{
  float position[3], quaternion[4], velocity[3], omega[3];
  float obs[SKYDUEL_OBS_DIM], action[SKYDUEL_ACTION_DIM], rates[3], thrust;
  int breach;
  readState(position, quaternion, velocity, omega);
  if (!engageRequested) {
    commanderRelaxPriority();
    phase = PHASE_WAITING;
    return;
  }
  breach = fenceBreach(position, velocity);
  if (breach == 2) {
    commanderRelaxPriority();
    crtpCommanderHighLevelStop();
    phase = PHASE_STOPPED;
    DEBUG_PRINT("hard fence: motors off\n");
    return;
  }
  if (now - lastPacketMs > SKYDUEL_STALE_MS) {
    enterHold(position, "opponent data stale");
    return;
  }
  if (breach == 1) {
    enterHold(position, "soft fence");
    return;
  }
  if (logGetFloat(ids.battery) < SKYDUEL_MIN_FLIGHT_VOLTAGE) {
    enterHold(position, "battery low");
    return;
  }
  skyduel_observe(position, quaternion, velocity, omega, opponentPosition, opponentVelocity, obs);
  skyduel_policy_act(obs, action);
  skyduel_action_to_command(action, rates, &thrust);
  sendRateSetpoint(rates, thrust);
}

void appMain(void)
{
  TickType_t wake;
  if (!findLogIds()) {
    DEBUG_PRINT("skyduel: a state-estimate log variable is missing; the app stays idle\n");
    return;
  }
  DEBUG_PRINT("skyduel %s app ready, waiting for the ground\n", SKYDUEL_POLICY_ROLE);
  wake = xTaskGetTickCount();
  while (1) {
    uint32_t now;
    vTaskDelayUntil(&wake, M2T(SKYDUEL_PERIOD_MS));
    receivePackets();
    now = nowMs();
    if (phase == PHASE_WAITING && engageRequested && anyPacket && now - lastPacketMs <= SKYDUEL_STALE_MS) {
      phase = PHASE_ENGAGED;
    }
    if (phase == PHASE_ENGAGED) {
      engagedStep(now);
    } else if (phase == PHASE_HOLDING && (int32_t)(now - phaseUntilMs) >= 0) {
      crtpCommanderHighLevelLand(0.0f, SKYDUEL_LAND_S);
      phase = PHASE_LANDING;
      phaseUntilMs = now + (uint32_t)((SKYDUEL_LAND_S + 0.5f) * 1000.0f);
    } else if (phase == PHASE_LANDING && (int32_t)(now - phaseUntilMs) >= 0) {
      crtpCommanderHighLevelStop();
      phase = PHASE_STOPPED;
    }
  }
}
