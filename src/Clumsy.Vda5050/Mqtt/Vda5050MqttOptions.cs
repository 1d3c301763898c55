using System.Globalization;
using System.Security.Cryptography;
using System.Security.Cryptography.X509Certificates;
using System.Text;

namespace Clumsy.Vda5050;

/// <summary>How a vehicle reaches its broker and names its topics (§6.2, §6.3).</summary>
/// <remarks>
/// <para><b>TLS.</b> With <see cref="UseTls"/> (<c>mqtts://</c>, see <see cref="FromBrokerUri"/>) the
/// broker's certificate is validated as usual: against the machine's trusted roots, and its name
/// against <see cref="Host"/>. A broker whose certificate comes from a private CA is trusted through
/// <see cref="CaCertificateFile"/> (<see cref="WithCaCertificateFile"/>, the CLI's <c>--ca FILE</c>);
/// then that CA, and only it, is the root of trust, and the name is still checked. Validation is
/// never switched off.</para>
/// <para><b>Threads.</b> Immutable once made; any thread. <see cref="Password"/> is never logged nor
/// published, and <see cref="ToString"/> shows it as <c>***</c>.</para>
/// </remarks>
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

    /// <summary>
    /// A PEM file with the certificate(s) of a private CA (<c>-----BEGIN CERTIFICATE-----</c>
    /// blocks), or null for the machine's trusted roots. When set, the broker's certificate must
    /// chain to one of these (and to nothing else: they replace the machine's roots for this
    /// connection), and its name must still match <see cref="Host"/>. Needs <see cref="UseTls"/>.
    /// The file is read when the client is made (<see cref="LoadCaCertificates"/>).
    /// </summary>
    public string? CaCertificateFile { get; init; }

    /// <summary>
    /// Whether TLS checks that no certificate of the broker's chain is revoked (online, from the CRLs the
    /// certificates name; the broker's own certificate may name none). Default true. A private CA with an
    /// intermediate that publishes no CRL fails this check (the refusal says so): only then, and knowingly,
    /// set it false; the chain, the dates and the name are still checked. The CLI has no flag for it yet.
    /// </summary>
    public bool CheckCertificateRevocation { get; init; } = true;

    /// <summary>
    /// These options with <see cref="CaCertificateFile"/> set to <paramref name="path"/>, after
    /// checking that the file can be read and holds at least one PEM certificate; what a command
    /// line's <c>--ca FILE</c> calls. TLS must be on (<c>mqtts://</c>): a CA for a plain
    /// connection would be ignored, so it is refused.
    /// </summary>
    /// <param name="path">The PEM file of the CA.</param>
    /// <returns>A copy of these options with the CA file.</returns>
    /// <exception cref="ArgumentException">TLS is off, or the file is missing, unreadable or holds
    /// no certificate; the message names the file and says which.</exception>
    public Vda5050MqttOptions WithCaCertificateFile(string path)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(path);
        Vda5050MqttOptions o = this with { CaCertificateFile = path };
        o.ThrowIfTlsOptionsInvalid();
        DisposeAll(o.LoadCaCertificates()!);
        return o;
    }

    /// <summary>
    /// Options for the broker of a URI: <c>mqtt://[user[:password]@]host[:port]</c> (port 1883 by
    /// default) or <c>mqtts://…</c> for TLS (port 8883 by default); user and password may be
    /// percent-encoded. The other options keep their defaults; set them with <c>with</c>.
    /// </summary>
    /// <param name="broker">The broker's URI.</param>
    /// <returns>The options: host, port, TLS, user name and password.</returns>
    /// <exception cref="ArgumentException">Not an <c>mqtt</c> or <c>mqtts</c> URI with a host. The message never holds the password.</exception>
    public static Vda5050MqttOptions FromBrokerUri(Uri broker)
    {
        ArgumentNullException.ThrowIfNull(broker);
        if (!broker.IsAbsoluteUri || broker.Scheme is not ("mqtt" or "mqtts") || broker.Host.Length == 0)
        {
            // Not the URI itself: it may hold a password.
            throw new ArgumentException("The broker must be mqtt://[user:password@]HOST[:PORT] or mqtts://…; the URI given is not.", nameof(broker));
        }

        bool tls = broker.Scheme == "mqtts";
        string? user = null;
        string? password = null;
        if (broker.UserInfo.Length > 0)
        {
            string[] parts = broker.UserInfo.Split(':', 2);
            user = Uri.UnescapeDataString(parts[0]);
            password = parts.Length > 1 ? Uri.UnescapeDataString(parts[1]) : null;
        }

        return new Vda5050MqttOptions
        {
            Host = broker.IdnHost.Trim('[', ']'),
            Port = broker.Port > 0 ? broker.Port : tls ? 8883 : 1883,
            UseTls = tls,
            Username = user,
            Password = password,
        };
    }

    /// <summary>
    /// Reads the certificates of <see cref="CaCertificateFile"/>; null when it is not set. The
    /// caller owns (and disposes) the collection's certificates.
    /// </summary>
    /// <returns>The certificates, at least one; or null.</returns>
    /// <exception cref="ArgumentException">The file is missing, unreadable, or holds no PEM
    /// certificate (or a broken one); the message names the file.</exception>
    public X509Certificate2Collection? LoadCaCertificates()
    {
        if (CaCertificateFile is not { } path)
        {
            return null;
        }

        const string Name = nameof(CaCertificateFile);
        if (Directory.Exists(path))
        {
            throw new ArgumentException($"The CA certificate file '{path}' is a directory; give the PEM file of the CA.", Name);
        }

        string text;
        try
        {
            text = File.ReadAllText(path);
        }
        catch (FileNotFoundException e)
        {
            throw new ArgumentException($"The CA certificate file '{path}' does not exist.", Name, e);
        }
        catch (DirectoryNotFoundException e)
        {
            throw new ArgumentException($"The CA certificate file '{path}' does not exist (nor its directory).", Name, e);
        }
        catch (Exception e) when (e is IOException or UnauthorizedAccessException or NotSupportedException or ArgumentException)
        {
            throw new ArgumentException($"The CA certificate file '{path}' cannot be read: {e.Message}", Name, e);
        }

        var certificates = new X509Certificate2Collection();
        try
        {
            certificates.ImportFromPem(text);
        }
        catch (CryptographicException e)
        {
            DisposeAll(certificates);
            throw new ArgumentException($"The CA certificate file '{path}' holds a PEM certificate that cannot be decoded: {e.Message}", Name, e);
        }

        if (certificates.Count == 0)
        {
            throw new ArgumentException($"The CA certificate file '{path}' holds no certificate: expected PEM, one or more '-----BEGIN CERTIFICATE-----' blocks.", Name);
        }

        return certificates;
    }

    /// <summary>Shows every option but the password, which is <c>***</c> when set.</summary>
    /// <returns>e.g. <c>Vda5050MqttOptions { Host = broker, Port = 8883, UseTls = True, Username = agv, Password = ***, … }</c>.</returns>
    public override string ToString()
    {
        var b = new StringBuilder("Vda5050MqttOptions { ");
        b.Append(CultureInfo.InvariantCulture, $"Host = {Host}, Port = {Port}, UseTls = {UseTls}, Username = {Username}, Password = {(Password is null ? "" : "***")}, ");
        b.Append(CultureInfo.InvariantCulture, $"CaCertificateFile = {CaCertificateFile}, CheckCertificateRevocation = {CheckCertificateRevocation}, InterfaceName = {InterfaceName}, MajorVersion = {MajorVersion}, ProtocolVersion = {ProtocolVersion}, ");
        b.Append(CultureInfo.InvariantCulture, $"StateInterval = {StateInterval}, VisualizationInterval = {VisualizationInterval}, ReconnectDelayMin = {ReconnectDelayMin}, ReconnectDelayMax = {ReconnectDelayMax}, ClientId = {ClientId} }}");
        return b.ToString();
    }

    private static void DisposeAll(X509Certificate2Collection certificates)
    {
        foreach (X509Certificate2 c in certificates)
        {
            c.Dispose();
        }
    }

    private void ThrowIfTlsOptionsInvalid()
    {
        if (CaCertificateFile is not null && !UseTls)
        {
            throw new ArgumentException($"CaCertificateFile '{CaCertificateFile}' is set but TLS is off: a private CA needs mqtts:// (UseTls).", nameof(CaCertificateFile));
        }
    }

    /// <summary>Throws when an option is out of range (the CA file itself is read by <see cref="LoadCaCertificates"/>).</summary>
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

        ThrowIfTlsOptionsInvalid();
    }
}
