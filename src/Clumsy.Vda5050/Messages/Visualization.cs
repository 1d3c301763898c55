using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The <c>visualization</c> message: the position and velocity, more often than the state.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Visualization : Vda5050Message
{
    /// <summary>Where the AGV is.</summary>
    [JsonPropertyName("agvPosition")]
    public AgvPosition? AgvPosition { get; set; }

    /// <summary>Its velocity in its own frame.</summary>
    [JsonPropertyName("velocity")]
    public Velocity? Velocity { get; set; }
}
