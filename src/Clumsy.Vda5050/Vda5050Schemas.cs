using System.Text;
using Json.Schema;

namespace Clumsy.Vda5050;

/// <summary>The official VDA 5050 2.1.0 JSON schemas, embedded in this assembly (MIT, see schemas/2.1.0/SOURCE.md).</summary>
/// <remarks><b>Threads.</b> Any thread; each schema is built once.</remarks>
public static class Vda5050Schemas
{
    /// <summary>The schema names: the topics.</summary>
    public static IReadOnlyList<string> Names { get; } = ["connection", "factsheet", "instantActions", "order", "state", "visualization"];

    private static readonly Dictionary<string, Lazy<JsonSchema>> s_schemas = Names.ToDictionary(
        n => n,
        n => new Lazy<JsonSchema>(() => Build(n), LazyThreadSafetyMode.ExecutionAndPublication),
        StringComparer.Ordinal);

    /// <summary>The text of one schema as shipped.</summary>
    /// <param name="name">A topic, e.g. <c>state</c>.</param>
    /// <returns>The schema's JSON text.</returns>
    /// <exception cref="ArgumentException">No such schema.</exception>
    public static string Text(string name)
    {
        if (!Names.Contains(name))
        {
            throw new ArgumentException($"There is no VDA 5050 2.1.0 schema '{name}'; there are {string.Join(", ", Names)}.", nameof(name));
        }

        using Stream s = typeof(Vda5050Schemas).Assembly.GetManifestResourceStream($"Clumsy.Vda5050.schemas.2.1.0.{name}.schema")
            ?? throw new InvalidOperationException($"The embedded schema {name}.schema is missing from the assembly.");
        using var reader = new StreamReader(s, Encoding.UTF8);
        return reader.ReadToEnd();
    }

    /// <summary>One schema, built.</summary>
    /// <param name="name">A topic, e.g. <c>order</c>.</param>
    /// <returns>The schema.</returns>
    /// <exception cref="ArgumentException">No such schema.</exception>
    public static JsonSchema Get(string name) =>
        s_schemas.TryGetValue(name, out Lazy<JsonSchema>? s) ? s.Value : throw new ArgumentException($"There is no VDA 5050 2.1.0 schema '{name}'.", nameof(name));

    private static JsonSchema Build(string name) =>
        JsonSchema.FromText(Text(name), new BuildOptions { SchemaRegistry = new SchemaRegistry() }, new Uri($"urn:clumsy:vda5050:2.1.0:{name}"));
}
