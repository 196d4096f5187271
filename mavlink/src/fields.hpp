#pragma once
// Each message's fields in MAVLink's wire order: the base fields sorted by type size, largest
// first (a stable sort of common.xml's declaration order), then the extension fields in
// declaration order. The first argument is the field's name in common.xml, which the
// CRC_EXTRA is computed from, so a wrong order, type, name or array length of a base field
// fails the static_asserts in codec.cpp.
#include "coni/mavlink/messages.hpp"

namespace coni::mavlink::detail {

template <class Message>
struct Fields;

template <>
struct Fields<Heartbeat> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("custom_mode", m.custom_mode);
    v("type", m.type);
    v("autopilot", m.autopilot);
    v("base_mode", m.base_mode);
    v("system_status", m.system_status);
    v("mavlink_version", m.mavlink_version);
  }
};

template <>
struct Fields<SetAttitudeTarget> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("time_boot_ms", m.time_boot_ms);
    v("q", m.q);
    v("body_roll_rate", m.body_roll_rate_radps);
    v("body_pitch_rate", m.body_pitch_rate_radps);
    v("body_yaw_rate", m.body_yaw_rate_radps);
    v("thrust", m.thrust_normalised);
    v("target_system", m.target_system);
    v("target_component", m.target_component);
    v("type_mask", m.type_mask);
    v.extensions();
    v("thrust_body", m.thrust_body_normalised);
  }
};

template <>
struct Fields<AttitudeQuaternion> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("time_boot_ms", m.time_boot_ms);
    v("q1", m.q1);
    v("q2", m.q2);
    v("q3", m.q3);
    v("q4", m.q4);
    v("rollspeed", m.rollspeed_radps);
    v("pitchspeed", m.pitchspeed_radps);
    v("yawspeed", m.yawspeed_radps);
    v.extensions();
    v("repr_offset_q", m.repr_offset_q);
  }
};

template <>
struct Fields<HighresImu> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("time_usec", m.time_usec);
    v("xacc", m.xacc_mps2);
    v("yacc", m.yacc_mps2);
    v("zacc", m.zacc_mps2);
    v("xgyro", m.xgyro_radps);
    v("ygyro", m.ygyro_radps);
    v("zgyro", m.zgyro_radps);
    v("xmag", m.xmag_gauss);
    v("ymag", m.ymag_gauss);
    v("zmag", m.zmag_gauss);
    v("abs_pressure", m.abs_pressure_hpa);
    v("diff_pressure", m.diff_pressure_hpa);
    v("pressure_alt", m.pressure_alt);
    v("temperature", m.temperature_degc);
    v("fields_updated", m.fields_updated);
    v.extensions();
    v("id", m.id);
  }
};

template <>
struct Fields<Odometry> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("time_usec", m.time_usec);
    v("x", m.x_m);
    v("y", m.y_m);
    v("z", m.z_m);
    v("q", m.q);
    v("vx", m.vx_mps);
    v("vy", m.vy_mps);
    v("vz", m.vz_mps);
    v("rollspeed", m.rollspeed_radps);
    v("pitchspeed", m.pitchspeed_radps);
    v("yawspeed", m.yawspeed_radps);
    v("pose_covariance", m.pose_covariance);
    v("velocity_covariance", m.velocity_covariance);
    v("frame_id", m.frame_id);
    v("child_frame_id", m.child_frame_id);
    v.extensions();
    v("reset_counter", m.reset_counter);
    v("estimator_type", m.estimator_type);
    v("quality", m.quality_percent);
  }
};

template <>
struct Fields<Timesync> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("tc1", m.tc1_ns);
    v("ts1", m.ts1_ns);
    v.extensions();
    v("target_system", m.target_system);
    v("target_component", m.target_component);
  }
};

template <>
struct Fields<CommandLong> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("param1", m.param1);
    v("param2", m.param2);
    v("param3", m.param3);
    v("param4", m.param4);
    v("param5", m.param5);
    v("param6", m.param6);
    v("param7", m.param7);
    v("command", m.command);
    v("target_system", m.target_system);
    v("target_component", m.target_component);
    v("confirmation", m.confirmation);
  }
};

template <>
struct Fields<CommandAck> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("command", m.command);
    v("result", m.result);
    v.extensions();
    v("progress", m.progress_percent);
    v("result_param2", m.result_param2);
    v("target_system", m.target_system);
    v("target_component", m.target_component);
  }
};

template <>
struct Fields<Statustext> {
  template <class M, class V>
  static constexpr void visit(M& m, V& v) {
    v("severity", m.severity);
    v("text", m.text);
    v.extensions();
    v("id", m.id);
    v("chunk_seq", m.chunk_seq);
  }
};

}  // namespace coni::mavlink::detail
