namespace Clumsy.Serial;

/// <summary>What a frame from the host to the motor controller asks for.</summary>
public enum MotorFrameKind
{
    /// <summary><c>S</c>: a set-point (speed and steering angle); it restarts a motor stopped by the timeout.</summary>
    SetPoint,

    /// <summary><c>Z</c>: stop the motor now (speed 0, angle 0).</summary>
    Zero,

    /// <summary><c>K</c>: the host is alive and the last set-point holds.</summary>
    KeepAlive,

    /// <summary><c>T</c>: set the controller's timeout, ms.</summary>
    SetTimeout,
}
