namespace Clumsy.Serial;

/// <summary>Settings of a <see cref="SimulatedMotorController"/>.</summary>
/// <remarks>Read once, when the controller is created.</remarks>
public sealed class SimulatedMotorControllerOptions
{
    /// <summary>The timeout until a <c>T</c> frame sets another (default 100 ms; 10 ms – 60 s).</summary>
    public TimeSpan Timeout { get; init; } = TimeSpan.FromMilliseconds(MotorProtocol.DefaultTimeoutMs);

    /// <summary>Whether it answers every line (<c>A</c>, <c>E</c>) and reports its timeout stops (<c>X</c>); default true.</summary>
    public bool SendReplies { get; init; } = true;

    /// <summary>The longest a reply's write may take before the reply is dropped (default 50 ms).</summary>
    public TimeSpan ReplyWriteTimeout { get; init; } = TimeSpan.FromMilliseconds(50);
}
