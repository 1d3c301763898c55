using System.Text.Json;
using System.Text.Json.Nodes;
using Json.Schema;

namespace Clumsy.Vda5050.Tests;

/// <summary>Checks messages against the official 2.1.0 schemas shipped in Clumsy.Vda5050, formats included.</summary>
internal static class SchemaAssert
{
    private static readonly Dictionary<string, JsonSchema> s_schemas = Vda5050Schemas.Names.ToDictionary(n => n, Build);

    /// <summary>Asserts that <paramref name="json"/> is a valid message of <paramref name="topic"/>.</summary>
    public static void Valid(string topic, string json)
    {
        IReadOnlyList<string> errors = Errors(topic, json);
        Assert.True(errors.Count == 0, $"{topic} does not match its schema: {string.Join("; ", errors)}\n{json}");
    }

    /// <summary>The schema errors of <paramref name="json"/> as <paramref name="topic"/>; empty when valid.</summary>
    public static IReadOnlyList<string> Errors(string topic, string json)
    {
        using JsonDocument doc = JsonDocument.Parse(json);
        EvaluationResults r = s_schemas[topic].Evaluate(doc.RootElement, new EvaluationOptions
        {
            OutputFormat = OutputFormat.List,
            RequireFormatValidation = true,
        });
        if (r.IsValid)
        {
            return [];
        }

        return (r.Details ?? []).Where(d => d.Errors is not null)
            .SelectMany(d => d.Errors!.Select(e => $"{d.InstanceLocation}: {e.Value}"))
            .ToList();
    }

    private static JsonSchema Build(string name)
    {
        string text = Vda5050Schemas.Text(name);
        if (name == "state")
        {
            // The 2.1.0 state schema's actionStatus enum lacks PAUSED, which the protocol text (§6.11) has: the text wins.
            JsonNode root = JsonNode.Parse(text)!;
            JsonArray statusEnum = root["properties"]!["actionStates"]!["items"]!["properties"]!["actionStatus"]!["enum"]!.AsArray();
            Assert.DoesNotContain(statusEnum, n => n!.GetValue<string>() == "PAUSED");
            statusEnum.Add("PAUSED");
            text = root.ToJsonString();
        }

        return JsonSchema.FromText(text, new BuildOptions { SchemaRegistry = new SchemaRegistry() }, new Uri($"urn:test:vda5050:{name}"));
    }
}
