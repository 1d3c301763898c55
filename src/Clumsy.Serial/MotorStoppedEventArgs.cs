namespace Clumsy.Serial;

/// <summary>The motor stopped.</summary>
public sealed class MotorStoppedEventArgs : EventArgs
{
    /// <summary>Creates the event's data.</summary>
    /// <param name="state">The controller's state just after the stop.</param>
    public MotorStoppedEventArgs(SimulatedMotorState state) => State = state;

    /// <summary>The controller's state just after the stop.</summary>
    public SimulatedMotorState State { get; }
}
