namespace Clumsy.Serial;

/// <summary>Settings of a <see cref="SerialMotorController"/>.</summary>
/// <remarks>Read once, when the controller is created; changing them later has no effect.</remarks>
public sealed class SerialMotorControllerOptions
{
    /// <summary>The longest a frame's write may take before it fails with a <see cref="TimeoutException"/> (default 20 ms, at least 1 ms).</summary>
    public TimeSpan WriteTimeout { get; init; } = TimeSpan.FromMilliseconds(20);

    /// <summary>
    /// When set, a <c>T</c> frame sets the controller's own timeout to this when the port opens
    /// (10 ms – 60 s, whole milliseconds); null (the default) leaves the controller's setting.
    /// </summary>
    public TimeSpan? ControllerTimeout { get; init; }

    /// <summary>Whether a background thread reads and counts the controller's replies (default true); turn it off when the controller sends none or another reader owns the input.</summary>
    public bool ReadReplies { get; init; } = true;
}
