namespace Clumsy.Serial;

/// <summary>Why a <see cref="SimulatedMotorController"/>'s motor stopped.</summary>
public enum MotorStopCause
{
    /// <summary>It has not stopped since it last ran, or it never ran.</summary>
    None,

    /// <summary>A set-point with speed 0.</summary>
    SetPoint,

    /// <summary>A zero frame (<c>Z</c>).</summary>
    Zero,

    /// <summary>No valid frame arrived within the controller's timeout.</summary>
    Timeout,
}
