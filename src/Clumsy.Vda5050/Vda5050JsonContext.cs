using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The source-generated serializer context of every message type.</summary>
[JsonSourceGenerationOptions(DefaultIgnoreCondition = JsonIgnoreCondition.WhenWritingNull, NumberHandling = JsonNumberHandling.Strict)]
[JsonSerializable(typeof(Order))]
[JsonSerializable(typeof(InstantActions))]
[JsonSerializable(typeof(State))]
[JsonSerializable(typeof(Connection))]
[JsonSerializable(typeof(Factsheet))]
[JsonSerializable(typeof(Visualization))]
internal sealed partial class Vda5050JsonContext : JsonSerializerContext
{
}
