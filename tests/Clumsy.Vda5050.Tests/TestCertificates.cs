using System.Net;
using System.Security.Cryptography;
using System.Security.Cryptography.X509Certificates;

namespace Clumsy.Vda5050.Tests;

/// <summary>
/// A private CA and a broker certificate it issued for 127.0.0.1 and localhost, written as PEM files,
/// made with .NET's CertificateRequest at test time (no openssl needed, nothing kept between runs).
/// </summary>
internal static class TestCertificates
{
    /// <summary>
    /// Writes <c>{name}-ca.pem</c>, <c>{name}-server.pem</c>, <c>{name}-server.key</c> into <paramref name="directory"/>.
    /// With <paramref name="intermediate"/> the CA signs an intermediate CA that signs the server's
    /// certificate, and the server's file holds both (as a broker sends its chain). No certificate
    /// names a CRL, as with many private CAs.
    /// </summary>
    /// <returns>The files, for mosquitto's listener (the CA file is also what the vehicle trusts).</returns>
    public static MosquittoTls Write(string directory, string name, bool intermediate = false)
    {
        DateTimeOffset now = DateTimeOffset.UtcNow;
        using var caKey = ECDsa.Create(ECCurve.NamedCurves.nistP256);
        using X509Certificate2 ca = NewCaRequest($"CN=Clumsy test CA {name}", caKey, pathLength: 1).CreateSelfSigned(now.AddDays(-1), now.AddDays(3));
        using var intermediateKey = ECDsa.Create(ECCurve.NamedCurves.nistP256);
        using X509Certificate2? intermediateCa = intermediate ? IssueCa(ca, intermediateKey, $"CN=Clumsy test intermediate {name}", now) : null;
        X509Certificate2 issuer = intermediateCa ?? ca;

        using var serverKey = ECDsa.Create(ECCurve.NamedCurves.nistP256);
        var serverRequest = new CertificateRequest("CN=localhost", serverKey, HashAlgorithmName.SHA256);
        serverRequest.CertificateExtensions.Add(new X509BasicConstraintsExtension(certificateAuthority: false, hasPathLengthConstraint: false, pathLengthConstraint: 0, critical: true));
        serverRequest.CertificateExtensions.Add(new X509KeyUsageExtension(X509KeyUsageFlags.DigitalSignature | X509KeyUsageFlags.KeyAgreement, critical: true));
        serverRequest.CertificateExtensions.Add(new X509EnhancedKeyUsageExtension([new Oid("1.3.6.1.5.5.7.3.1")], critical: false)); // serverAuth
        serverRequest.CertificateExtensions.Add(X509AuthorityKeyIdentifierExtension.CreateFromCertificate(issuer, includeKeyIdentifier: true, includeIssuerAndSerial: false));
        var names = new SubjectAlternativeNameBuilder();
        names.AddIpAddress(IPAddress.Loopback);
        names.AddDnsName("localhost");
        serverRequest.CertificateExtensions.Add(names.Build());
        using X509Certificate2 server = serverRequest.Create(issuer, now.AddDays(-1), now.AddDays(1), RandomNumberGenerator.GetBytes(16));

        var files = new MosquittoTls(Path.Combine(directory, $"{name}-ca.pem"), Path.Combine(directory, $"{name}-server.pem"), Path.Combine(directory, $"{name}-server.key"));
        File.WriteAllText(files.CaFile, ca.ExportCertificatePem() + "\n");
        File.WriteAllText(files.CertFile, server.ExportCertificatePem() + "\n" + (intermediateCa is null ? "" : intermediateCa.ExportCertificatePem() + "\n"));
        File.WriteAllText(files.KeyFile, serverKey.ExportPkcs8PrivateKeyPem() + "\n");
        return files;
    }

    private static CertificateRequest NewCaRequest(string subject, ECDsa key, int pathLength)
    {
        var request = new CertificateRequest(subject, key, HashAlgorithmName.SHA256);
        request.CertificateExtensions.Add(new X509BasicConstraintsExtension(certificateAuthority: true, hasPathLengthConstraint: true, pathLengthConstraint: pathLength, critical: true));
        request.CertificateExtensions.Add(new X509KeyUsageExtension(X509KeyUsageFlags.KeyCertSign | X509KeyUsageFlags.CrlSign, critical: true));
        request.CertificateExtensions.Add(new X509SubjectKeyIdentifierExtension(request.PublicKey, critical: false));
        return request;
    }

    private static X509Certificate2 IssueCa(X509Certificate2 ca, ECDsa key, string subject, DateTimeOffset now)
    {
        CertificateRequest request = NewCaRequest(subject, key, pathLength: 0);
        request.CertificateExtensions.Add(X509AuthorityKeyIdentifierExtension.CreateFromCertificate(ca, includeKeyIdentifier: true, includeIssuerAndSerial: false));
        using X509Certificate2 issued = request.Create(ca, now.AddDays(-1), now.AddDays(2), RandomNumberGenerator.GetBytes(16));
        return issued.CopyWithPrivateKey(key);
    }
}
