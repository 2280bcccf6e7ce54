/* Test stub (declarations only) for the part of the firmware's stabilizer_types.h the app uses. */
#ifndef SKYDUEL_STUB_STABILIZER_TYPES_H
#define SKYDUEL_STUB_STABILIZER_TYPES_H
#include <stdbool.h>
#include <stdint.h>
typedef struct { uint32_t timestamp; float roll; float pitch; float yaw; } attitude_t;
typedef struct { uint32_t timestamp; float w; float x; float y; float z; } quaternion_t;
typedef struct { uint32_t timestamp; float x; float y; float z; } vector3_t;
typedef enum mode_e { modeDisable = 0, modeAbs, modeVelocity } stab_mode_t;
typedef struct {
  stab_mode_t x, y, z, roll, pitch, yaw, quat;
} setpoint_mode_t;
typedef struct setpoint_s {
  uint32_t timestamp;
  attitude_t attitude;
  attitude_t attitudeRate;
  quaternion_t attitudeQuaternion;
  float thrust;
  vector3_t position;
  vector3_t velocity;
  vector3_t acceleration;
  vector3_t jerk;
  bool velocity_body;
  setpoint_mode_t mode;
} setpoint_t;
#endif
