namespace Clumsy.Vda5050;

/// <summary>How a vehicle reaches its broker and names its topics (§6.2, §6.3).</summary>
/// <remarks><b>Threads.</b> Immutable once made; any thread. <see cref="Password"/> is never logged nor published.</remarks>
public sealed record Vda5050MqttOptions
{
    /// <summary>The broker's host name or address. Default 127.0.0.1.</summary>
    public string Host { get; init; } = "127.0.0.1";

    /// <summary>The broker's port. Default 1883.</summary>
    public int Port { get; init; } = 1883;

    /// <summary>Whether to speak TLS to the broker (mqtts).</summary>
    public bool UseTls { get; init; }

    /// <summary>User name for the broker, or null.</summary>
    public string? Username { get; init; }

    /// <summary>Password for the broker, or null. Never logged or published.</summary>
    public string? Password { get; init; }

    /// <summary>The first topic level. Default <c>uagv</c>.</summary>
    public string InterfaceName { get; init; } = "uagv";

    /// <summary>The second topic level: the major protocol version with a leading v. Default <c>v2</c>.</summary>
    public string MajorVersion { get; init; } = "v2";

    /// <summary>The protocol version in every header. Default <c>2.1.0</c>; <c>2.0.0</c> for 2.0 masters that drop other versions.</summary>
    public string ProtocolVersion { get; init; } = "2.1.0";

    /// <summary>A state is published at least this often, events or not (§6.10: at the latest every 30 s). Default 30 s.</summary>
    public TimeSpan StateInterval { get; init; } = TimeSpan.FromSeconds(30);

    /// <summary>How often visualization is published. Default 1 s.</summary>
    public TimeSpan VisualizationInterval { get; init; } = TimeSpan.FromSeconds(1);

    /// <summary>First wait before reconnecting to a lost broker; doubled after each failed attempt. Default 100 ms.</summary>
    public TimeSpan ReconnectDelayMin { get; init; } = TimeSpan.FromMilliseconds(100);

    /// <summary>Longest wait between reconnect attempts. Default 5 s.</summary>
    public TimeSpan ReconnectDelayMax { get; init; } = TimeSpan.FromSeconds(5);

    /// <summary>The MQTT client id; null for <c>manufacturer-serialNumber</c>.</summary>
    public string? ClientId { get; init; }

    /// <summary>Throws when an option is out of range.</summary>
    /// <exception cref="ArgumentException">The message names the option.</exception>
    public void ThrowIfInvalid()
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(Host, nameof(Host));
        if (Port is < 1 or > 65535)
        {
            throw new ArgumentException($"Port must be 1 – 65535; it is {Port}.", nameof(Port));
        }

        foreach ((string name, string value) in new[] { (nameof(InterfaceName), InterfaceName), (nameof(MajorVersion), MajorVersion) })
        {
            if (string.IsNullOrWhiteSpace(value) || value.IndexOfAny(['/', '$', '+', '#']) >= 0)
            {
                throw new ArgumentException($"{name} '{value}' must be non-empty and hold no / $ + #.", name);
            }
        }

        if (StateInterval <= TimeSpan.Zero || StateInterval > TimeSpan.FromSeconds(30))
        {
            throw new ArgumentException($"StateInterval must be above 0 and at most 30 s (§6.10); it is {StateInterval}.", nameof(StateInterval));
        }

        if (ReconnectDelayMin <= TimeSpan.Zero || ReconnectDelayMax < ReconnectDelayMin)
        {
            throw new ArgumentException("ReconnectDelayMin must be positive and at most ReconnectDelayMax.", nameof(ReconnectDelayMin));
        }

        if (VisualizationInterval < TimeSpan.FromMilliseconds(10))
        {
            throw new ArgumentException($"VisualizationInterval must be at least 10 ms; it is {VisualizationInterval}.", nameof(VisualizationInterval));
        }
    }
}
