namespace Clumsy.Vda5050;

/// <summary>The state after a change.</summary>
/// <param name="state">The snapshot.</param>
/// <remarks><b>Threads.</b> The snapshot is the handler's own copy.</remarks>
public sealed class StateChangedEventArgs(State state) : EventArgs
{
    /// <summary>The state after the change (header not stamped).</summary>
    public State State { get; } = state;
}
