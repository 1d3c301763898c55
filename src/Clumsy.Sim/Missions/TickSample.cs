using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>One control tick of a mission run.</summary>
/// <param name="TimeNs">When the state was taken (right after the tick's <c>MoveNext()</c>), ns since the mission start.</param>
/// <param name="Row">The row.</param>
/// <param name="Action">The action within the row.</param>
/// <param name="Phase">The part of the action (<c>line</c>, <c>waitClear</c>, <c>line (resumed)</c>, …).</param>
/// <param name="State">The vehicle's true state, commands included.</param>
/// <param name="Read">The last pose a movement read (<see cref="SimulatedVehicle.LastPoseReading"/>: what <c>ReadPose</c> returned, with the localisation's noise).</param>
/// <param name="LatenessNs">How late the tick started against its deadline <c>t0 + k·P</c>, ns.</param>
internal readonly record struct TickSample(long TimeNs, int Row, int Action, string Phase, SimulatedVehicleState State, Pose Read, long LatenessNs);
