namespace Clumsy.Serial;

/// <summary>
/// One frame from the host to the motor controller, in the units of the wire: integer mm/s and
/// milliradians (see <c>docs/serial-protocol.md</c>).
/// </summary>
/// <param name="Kind">What the frame asks for.</param>
/// <param name="Sequence">The frame's sequence number, 0 – <see cref="MotorProtocol.MaxSequence"/>; replies name it.</param>
/// <param name="Speed">Drive-wheel speed, mm/s (<see cref="MotorFrameKind.SetPoint"/> only).</param>
/// <param name="AngleMrad">Steering angle, milliradians (<see cref="MotorFrameKind.SetPoint"/> only).</param>
/// <param name="TimeoutMs">The controller timeout, ms (<see cref="MotorFrameKind.SetTimeout"/> only).</param>
public readonly record struct MotorFrame(MotorFrameKind Kind, int Sequence, int Speed = 0, int AngleMrad = 0, int TimeoutMs = 0);
